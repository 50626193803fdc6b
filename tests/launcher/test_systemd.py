"""deploy/systemd: every unit passes `systemd-analyze verify` (its keys, and
executables that exist), with /opt/mtqwale pointed at this checkout."""
import glob
import os
import shutil
import subprocess

import pytest

from conftest import REPO

UNITS = sorted(glob.glob(os.path.join(REPO, "deploy", "systemd", "*.service")))


@pytest.mark.skipif(shutil.which("systemd-analyze") is None, reason="needs systemd-analyze")
def test_units_verify(tmp_path):
    assert {os.path.basename(u) for u in UNITS} == {
        "mtq-actor@.service", "mtq-replay.service", "mtq-learner.service",
        "mtq-discriminator.service", "mtq-discovery@.service"}
    names = []
    for unit in UNITS:
        text = open(unit).read().replace("/opt/mtqwale", REPO)
        name = os.path.basename(unit).replace("@.", "@0.")  # an instance of each template
        (tmp_path / name).write_text(text)
        names.append(name)
    if not os.path.exists(os.path.join(REPO, "build", "bin", "mtq-actor")):
        pytest.skip("needs the build (ExecStart must be executable)")
    p = subprocess.run(["systemd-analyze", "verify", "--man=no"] + names, cwd=tmp_path,
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert p.stdout + p.stderr == "", "warnings: " + p.stdout + p.stderr


def test_every_role_of_the_launcher_has_a_unit():
    from mtqlib.processes import ROLE_BINARY
    have = {os.path.basename(u).split("@")[0].split(".")[0] for u in UNITS}
    assert {"mtq-" + r for r in ROLE_BINARY if r != "heartbeat"} | {"mtq-discovery"} == have
