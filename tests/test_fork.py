"""The forked worker (swgcad._fork): a child stopped at any moment dies quietly."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from swgcad._fork import can_fork

_SCRIPT = textwrap.dedent(
    """
    import signal, time
    from swgcad._fork import Forked

    class Terminated(Exception):
        pass

    def on_sigterm(signum, frame):  # as the command line's handler: it raises
        raise Terminated("terminated")

    signal.signal(signal.SIGTERM, on_sigterm)
    for _ in range(40):
        job = Forked(time.sleep, 5.0, parallel=True)
        assert job.forked
        job.cancel()  # SIGTERM at once, often while the child is still starting
    print("done")
    """
)


@pytest.mark.skipif(not can_fork(), reason="no fork on this platform")
def test_a_child_stopped_while_it_starts_prints_no_traceback():
    """The child inherits the parent's Python SIGTERM handler until it sets its own; it is forked
    with SIGINT and SIGTERM blocked, so a stop in that window waits and then kills it.  Without
    the mask about a quarter of these 40 children printed the handler's traceback."""
    r = subprocess.run([sys.executable, "-c", _SCRIPT], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "done", r.stderr
    assert "Traceback" not in r.stderr, r.stderr
