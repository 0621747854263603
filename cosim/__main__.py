"""``python -m cosim`` runs the ``ism-cosim`` command line (:func:`cosim.cli.main`)."""

import sys

from .cli import main

sys.exit(main())
