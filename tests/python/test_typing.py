"""``mypy --strict`` on a user's script that uses the public API passes (tests/typing/user_script.py),
and the same checker refuses the mistakes the types are there to catch."""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "tests/typing/user_script.py"


def mypy(path: Path, cache: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "mypy", "--strict", "--cache-dir", str(cache), str(path)],
                          capture_output=True, text=True, cwd=path.parent)


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("mypy_cache")  # shared: numpy's stubs are analysed once


def test_user_script_passes_mypy_strict(cache):
    out = mypy(SCRIPT, cache)
    assert out.returncode == 0, out.stdout + out.stderr


def test_wrong_method_and_message_field_are_type_errors(tmp_path, cache):
    bad = tmp_path / "bad_user_script.py"
    bad.write_text(
        "import numpy as np\n"
        "import psvf_lcm\n"
        "from psvf import filter_command\n"
        "v = filter_command(np.eye(6), np.ones(6), 0.5, method='cones')\n"
        "m = psvf_lcm.joint_state_t()\n"
        "m.positions = [0.0]\n"
    )
    out = mypy(bad, cache)
    assert out.returncode == 1, out.stdout
    assert 'Argument "method" to "filter_command" has incompatible type "Literal[\'cones\']"' in out.stdout
    assert '"joint_state_t" has no attribute "positions"' in out.stdout


def test_the_message_union_names_every_message_type():
    from typing import get_args

    from psvf.runtime import messages

    assert set(get_args(messages.Message)) == set(messages.TYPES)
