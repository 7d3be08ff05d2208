"""`python -m clearstereo ...` and `torchrun -m clearstereo train ...`."""

import sys

from clearstereo.cli import main

sys.exit(main())
