"""Without numba (the ``fast`` extra) the package imports and runs as before, and asking for the
compiled IR kernel ends in one line naming the extra (``errors.describe``)."""

from __future__ import annotations

import subprocess
import sys

# numba made unimportable (as if not installed), whether or not it is installed here.
WITHOUT_NUMBA = """
import sys
sys.modules["numba"] = None
from ciberrato_gym.errors import describe
from ciberrato_gym.formats import parse_lab
from ciberrato_gym.physics import fast_ir
from ciberrato_gym.physics.world import World
from ciberrato_gym.resources import labs_dir
print(fast_ir.available())
world = World(parse_lab(labs_dir() / "rmi-2425/C4-lab.xml"))
try:
    fast_ir.fast_ir_distances(world, 3.0, 3.0, 0.0, (0.0,))
except ImportError as err:
    print(describe(err))
print("numba" in sys.modules and sys.modules["numba"] is not None)
"""


def test_without_numba_the_kernel_is_refused_in_one_line_naming_the_extra() -> None:
    done = subprocess.run(
        [sys.executable, "-c", WITHOUT_NUMBA], capture_output=True, text=True, timeout=120, check=True
    )
    assert done.stdout.splitlines() == [
        "False",
        'numba is not installed (an optional dependency); install it with: pip install -e ".[fast]" '
        "(in the ciberrato-gym checkout)",
        "False",
    ]
