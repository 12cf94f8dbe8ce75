"""python3 -m occnl_pack PACK ... (or python3 scripts/occnl_pack ... from a source tree)."""
import os
import sys

if not __package__:  # run as a directory: its parent holds the package, and the directory
    here = os.path.dirname(os.path.abspath(__file__))  # itself must not shadow `torch`
    sys.path = [p for p in sys.path if os.path.abspath(p or ".") != here]
    sys.path.insert(0, os.path.dirname(here))

from occnl_pack import main  # noqa: E402

sys.exit(main())
