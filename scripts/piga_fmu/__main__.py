"""`python -m piga_fmu`: the same as the `piga-fmu` command."""
import sys

from .cli import main

sys.exit(main())
