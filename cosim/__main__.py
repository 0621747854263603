"""``python -m cosim`` runs the ``ism-cosim`` command line (:func:`cosim.cli.main`)."""

import sys

from .cli import main

if __name__ == "__main__":   # importing the module (the API reference does) runs nothing
    sys.exit(main())
