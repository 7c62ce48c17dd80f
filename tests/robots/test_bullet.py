"""robots.bullet imports pybullet without its build-time banner on stderr."""

import subprocess
import sys

BANNER = "pybullet build time"


def _stderr_of(code: str) -> str:
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stderr


def test_plain_import_prints_the_banner_so_the_check_below_means_something():
    assert BANNER in _stderr_of("import pybullet")


def test_robots_bullet_keeps_the_banner_off_stderr_and_stderr_still_works():
    err = _stderr_of("import sys; from robots.bullet import pb; import pybullet; assert pb is pybullet; "
                     "print('after', file=sys.stderr)")
    assert BANNER not in err
    assert err.strip() == "after"


def test_the_cli_prints_no_banner(tmp_path):
    scene = tmp_path / "s.json"
    subprocess.run([sys.executable, "-m", "tamp.cli", "scene", "generate", "--objects", "2", "--max-height", "1",
                    "--layout", "sim", "-o", str(scene)], check=True, timeout=120)
    err = _stderr_of(f"import sys; from tamp.cli import main; sys.argv = ['tamp']; "
                     f"main(['view', {str(scene)!r}, '--png', {str(tmp_path / 'v.png')!r}])")
    assert BANNER not in err
