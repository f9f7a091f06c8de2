"""Packaging: the pinned runtime closure (constraints.txt), the extras, and .ci/setup's system step."""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import tomllib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _constraints_module():
    spec = importlib.util.spec_from_file_location("ci_constraints", REPO / ".ci" / "constraints.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_constraints_pin_the_whole_runtime_closure_as_installed():
    c = _constraints_module()
    assert c.problems() == []
    pins = c.read_pins()
    for req in c.direct_requirements():  # every direct dependency, within pyproject's range
        assert c.canonical(req.name) in pins


def test_a_stale_or_missing_pin_is_reported(tmp_path):
    c = _constraints_module()
    text = (REPO / "constraints.txt").read_text()
    bad = tmp_path / "constraints.txt"
    bad.write_text(
        text.replace("\nnumpy==", "\n# numpy==").replace("scipy==", "scipy==0.1") + "left-pad==1.0\n"
    )
    found = c.problems(bad)
    assert any(p.startswith("numpy: a runtime dependency with no pin") for p in found), found
    assert any(p.startswith("left-pad: pinned but not a runtime dependency") for p in found), found
    assert any(p.startswith("scipy==0.1") and "not allowed by pyproject.toml" in p for p in found), found


def test_extras_keep_dev_tools_out_of_test():
    extras = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    names = {k: {r.split(">")[0].split("=")[0].split("[")[0].strip() for r in v} for k, v in extras.items()}
    assert "ruff" not in names["test"] and "ruff" in names["dev"]
    assert "uwbnav[test]" in extras["dev"]
    assert {"pytest", "pytest-asyncio", "hypothesis"} <= names["test"]


def test_installs_use_the_constraints():
    assert "-c constraints.txt" in (REPO / ".ci" / "setup").read_text()
    assert '-c "$PREFIX/src/constraints.txt"' in (REPO / "systemd" / "install.sh").read_text()
    assert "pip install -c /opt/uwbnav/src/constraints.txt" in (REPO / "docs" / "pi-setup.md").read_text()


# ---------------------------------------------------------------- .ci/setup's system packages


def _stub_path(tmp_path: Path, *, uid: int, missing: str, sudo: str | None) -> tuple[dict, Path]:
    """A PATH of stubs: id, dpkg (these packages missing), apt-get and sudo log what they are asked."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir(parents=True)
    log = tmp_path / "calls.log"
    for real in ("bash", "dirname"):
        os.symlink(shutil.which(real), bin_dir / real)
    stubs = {
        "id": f"#!{shutil.which('bash')}\necho {uid}\n",
        "dpkg": f'#!{shutil.which("bash")}\ncase " {missing} " in *" $2 "*) exit 1;; esac\nexit 0\n',
        "apt-get": f'#!{shutil.which("bash")}\necho "apt-get $*" >> {log}\n',
    }
    if sudo is not None:  # "ok": sudo -n works; "password": it would ask
        stubs["sudo"] = (
            f"#!{shutil.which('bash')}\n"
            f'if [ "$1" = -n ] && [ "$2" = true ]; then [ {sudo} = ok ]; exit; fi\n'
            f'echo "sudo $1" >> {log}\n[ "$1" = -n ] && shift\nexec "$@"\n'
        )
    for name, body in stubs.items():
        (bin_dir / name).write_text(body)
        (bin_dir / name).chmod(0o755)
    return {"PATH": str(bin_dir), "HOME": str(tmp_path)}, log


def _setup(env: dict) -> subprocess.CompletedProcess:
    return subprocess.run(
        [shutil.which("bash"), str(REPO / ".ci" / "setup"), "--system-only"],
        env=env,
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=60,
    )


@pytest.mark.parametrize(
    ("uid", "sudo", "prefix"), [(0, None, ""), (1000, "ok", "sudo -n\n")], ids=["root", "sudo"]
)
def test_setup_installs_the_missing_packages_as_root_or_with_sudo(tmp_path, uid, sudo, prefix):
    env, log = _stub_path(tmp_path, uid=uid, missing="espeak-ng chromium", sudo=sudo)
    r = _setup(env)
    assert r.returncode == 0, r.stderr
    calls = log.read_text()
    assert calls.startswith(prefix)
    assert "install -y -qq --no-install-recommends espeak-ng chromium" in calls


def test_setup_without_root_or_sudo_says_exactly_what_to_install(tmp_path):
    for sudo in (None, "password"):  # no sudo at all, or one that would ask with no terminal
        env, log = _stub_path(tmp_path / str(sudo), uid=1000, missing="espeak-ng libespeak-ng1", sudo=sudo)
        r = _setup(env)
        assert r.returncode == 1
        assert "apt-get install -y --no-install-recommends espeak-ng libespeak-ng1" in r.stderr
        assert "not root and no usable sudo" in r.stderr
        assert not log.exists()


def test_setup_with_everything_installed_asks_for_nothing(tmp_path):
    env, log = _stub_path(tmp_path, uid=1000, missing="", sudo=None)
    r = _setup(env)
    assert r.returncode == 0 and r.stderr == ""
    assert not log.exists()
