"""``python -m nnftsmc``: the ``nnftsmc`` command."""

import sys

from .cli import main

sys.exit(main())
