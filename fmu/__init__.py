"""cemg.fmus: the C sources of the project's FMUs (one shared FMI 2.0 layer in ``common/``, one
``model.c`` + ``config.h`` per model) and their build (:mod:`cemg.fmus.builder`, which writes each FMU's
``modelDescription.xml`` from its C variable table, :mod:`cemg.fmus.model_description`), installed with the
package so that any install can build them."""
