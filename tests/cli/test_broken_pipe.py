"""A reader that goes away (`coopdrive scenarios | head -1`) ends the command quietly."""

from __future__ import annotations

import subprocess
import sys


def test_closed_stdout_gives_no_traceback() -> None:
    code = "import sys; from agents.cli import main; sys.exit(main(['scenarios', '--paths']))"
    p = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    assert p.stdout is not None and p.stderr is not None
    p.stdout.close()  # the reader is gone before anything is written
    err = p.stderr.read().decode()
    assert p.wait(timeout=60) == 0
    assert "Traceback" not in err and "BrokenPipe" not in err, err
