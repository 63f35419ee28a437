"""``python -m dampfit``: the ``dampfit`` program."""
from dampfit.cli.main import run

if __name__ == "__main__":  # pragma: no cover
    run()
