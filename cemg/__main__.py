"""``python -m cemg`` is the ``cemg`` command."""
import sys

from cemg.cli import main

sys.exit(main())
