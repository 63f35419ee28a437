"""What every layer of dampfit may use and that is no damper physics: atomic output files
(:mod:`~dampfit.common.output`), matplotlib figures without a display
(:mod:`~dampfit.common.figures`), the progress line (:mod:`~dampfit.common.progress`) and the
tool version.  Imports nothing else of dampfit."""
