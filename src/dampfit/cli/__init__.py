"""The ``dampfit`` command line, the top layer: :mod:`~dampfit.cli.main` is the program, one
module per command group, :mod:`~dampfit.cli.util` what they share."""
