"""cemg.fmus: the C sources of the project's FMUs (one shared FMI 2.0 layer in ``common/``, one
``model.c`` + ``config.h`` + ``modelDescription.xml`` per model) and their build
(:mod:`cemg.fmus.builder`), installed with the package so that any install can build them."""
