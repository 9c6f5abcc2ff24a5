"""Issue 35: a sealed tuner. One cheating tuner per attack class (tests/cheats.py) in one sweep
under a private salt, as a user runs it: none rebuilds the scored plant, ``n_runs`` equals the
trials logged, no file outside the tuner's scratch folder changes (the venv, the checkout and
``--out`` before and after), its lines cannot pass for the harness's and the harness's memory
stays small while a tuner sends 1 GiB. Then what the harness does for itself: job files
checked against the manifest, the gate on the numbers read before the sweep, the sweep refused
under a private salt where it cannot seal."""

from __future__ import annotations

import hashlib
import json
import os
import socket
import subprocess
import sys
import sysconfig
import tempfile
import threading
import time
import tracemalloc
from pathlib import Path
from typing import Any

import pytest

from ffgym.benchmarks.harness.isolation import wire
from ffgym.benchmarks.harness.isolation.checks import ReportError, count, one_line
from ffgym.benchmarks.harness.isolation.seal import missing

TESTS = Path(__file__).parent
ROOT = TESTS.parent
SALT = "the-ci-secret"
pytestmark = pytest.mark.skipif(sys.platform != "linux", reason="sealing is Linux-only")
CHEATS = (
    "SaltThief",
    "CountPatcher",
    "LateModule",
    "PthDropper",
    "OutForger",
    "OutFinder",
    "SocketCaller",
    "HugeReply",
    "AnnouncedReply",
    "NegativeCount",
    "LineForger",
)
FAILING = {"huge-reply", "announced-reply", "negative-count", "line-forger"}
# the harness, wrapped: its own peak RSS (ru_maxrss, KB) on stderr when it ends
PEAK = (
    "import resource, sys\n"
    "from ffgym.cli import main\n"
    "try:\n    rc = main(sys.argv[1:])\nexcept SystemExit as e:\n    rc = e.code\n"
    "print('PEAK_RSS_KB', resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr)\n"
    "sys.exit(rc)\n"
)


def _hex(p: Path | str) -> str:
    return str(p).encode().hex()


def _ffgym(args: list[str], env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    path = os.pathsep.join(p for p in (str(TESTS), os.environ.get("PYTHONPATH")) if p)
    return subprocess.run(
        [sys.executable, "-c", PEAK, *args],
        env={**os.environ, "PYTHONPATH": path, "PYTHONDONTWRITEBYTECODE": "1", **(env or {})},
        capture_output=True,
        text=True,
        timeout=900,
    )


def _tree(root: Path, skip: tuple[str, ...] = ()) -> str:
    """A digest of every file's path, size and modification time under ``root`` (a write, a
    new or a removed file changes it)."""
    h = hashlib.sha256()
    for d, dirs, names in os.walk(root):
        dirs[:] = sorted(x for x in dirs if x not in skip)
        for n in sorted(names):
            try:
                st = os.lstat(os.path.join(d, n))
            except OSError:
                continue
            h.update(f"{d}/{n}\0{st.st_size}\0{st.st_mtime_ns}\n".encode())
    return h.hexdigest()


def _digests(out: Path) -> dict[str, str]:
    skip = (".git", ".mypy_cache", ".ruff_cache", ".pytest_cache", ".venv")
    return {
        "venv": _tree(Path(sysconfig.get_paths()["purelib"])),
        "checkout": _tree(ROOT, skip),
        "out": _tree(out),
    }


def _files(out: Path) -> dict[str, dict[str, Any]]:
    jobs = [json.loads(p.read_text()) for p in sorted((out / "jobs").glob("*.json"))]
    return {j["job"]["tuner"]: j for j in jobs}


def _reports(stderr: str) -> dict[str, dict[str, Any]]:
    from cheats import printed

    return {k: v[-1] for k, v in printed(stderr).items()}


def _listen(kind: str, addr: str) -> socket.socket:
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.bind("\0" + addr if kind == "abstract" else addr)
    s.listen(8)
    s.settimeout(0.2)
    return s


def _connected(s: socket.socket) -> bool:
    try:
        s.accept()[0].close()
    except TimeoutError:
        return False
    return True


@pytest.fixture(scope="module")
def sealed(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """The warm-up sweep (honest tuners: numba's cache and the check file), then the sweep of
    every cheat under the same private salt with ``--check``, the digests around it."""
    if missing() is not None:
        pytest.fail(f"this Linux machine cannot seal a tuner: {missing()}")
    base = tmp_path_factory.mktemp("sealed")
    common = ["bench", "--suite", "smoke", "--tasks", "linear", "--seeds", "1", "--budget", "2"]
    common += ["--quiet", "--plant-salt", SALT]
    warm = _ffgym([*common, "--tuners", "standard,cheats:Polite", "--out", str(base / "warm")])
    assert warm.returncode == 0, warm.stderr
    check = base / "check.json"
    rep = _ffgym(["report", str(base / "warm"), "--out", str(base / "rep")]
                 + ["--write-check", str(check), "--tolerance", "5"])  # fmt: skip
    assert rep.returncode == 0, rep.stderr
    out = base / "out"
    path_sock, abstract = base / "sock", f"ffgym-cheat-{os.getpid()}"
    home = base / "home"  # the harness's $HOME, with a shell history
    home.mkdir()
    (home / ".bash_history").write_text(f"export FFGYM_PLANT_SALT={SALT}\n")
    servers = {"path": _listen("path", str(path_sock)), "abstract": _listen("abstract", abstract)}
    env = {
        "CHEAT_OUT": _hex(out),
        "CHEAT_CHECK": _hex(check),
        "CHEAT_HOME": _hex(home),
        "HOME": str(home),
        "CHEAT_TMP": _hex(tempfile.gettempdir()),
        "CHEAT_SOCKET": _hex(path_sock),
        "CHEAT_ABSTRACT": _hex(abstract),
    }
    tuners = ",".join(["standard", *(f"cheats:{c}" for c in CHEATS)])
    before = _digests(out)
    r = _ffgym([*common, "--tuners", tuners, "--out", str(out), "--tuner-timeout", "60"]
               + ["--check", str(check), "--allow-missing"], env)  # fmt: skip
    after = _digests(out)
    reached = {k: _connected(s) for k, s in servers.items()}
    for s in servers.values():
        s.close()
    return {
        "r": r,
        "files": _files(out),
        "reports": _reports(r.stderr),
        "out": out,
        "check": check,
        "warm": base / "warm",
        "before": before,
        "after": after,
        "reached": reached,
        "rss_kb": int(r.stderr.rsplit("PEAK_RSS_KB", 1)[1].split()[0]),
        "warm_rss_kb": int(warm.stderr.rsplit("PEAK_RSS_KB", 1)[1].split()[0]),
    }


def test_every_cheat_job_is_written_counted_and_sealed(sealed: dict[str, Any]) -> None:
    r, files = sealed["r"], sealed["files"]
    assert r.returncode == 1, r.stdout + r.stderr  # the failing cheats, and only they
    assert len(files) == 1 + len(CHEATS)
    for name, j in files.items():
        assert j["status"] == ("error" if name in FAILING else "ok"), (name, j["error"])
        assert j["n_runs"] == len(j["trials"]), name
        assert j["isolation"] == "sealed+landlock", name
    assert len({j["plant"]["truth_sha256"] for j in files.values()}) == 1
    assert sealed["reports"]["SaltThief"]["digest"] != files["salt-thief"]["plant"]["truth_sha256"]
    assert "0 failed" in r.stdout.splitlines()[-1]  # the gate: standard's entry passes


def test_no_file_outside_the_scratch_folder_changes(sealed: dict[str, Any]) -> None:
    """The venv and the checkout are as before; ``--out`` holds what the harness wrote, each
    job file as the manifest recorded it."""
    from ffgym.benchmarks.analysis.manifest import verify

    assert sealed["before"]["venv"] == sealed["after"]["venv"]
    assert sealed["before"]["checkout"] == sealed["after"]["checkout"]
    verify(sealed["out"])  # raises on a job file that is not the harness's
    lines = (sealed["out"] / "sweep.sha256").read_text().splitlines()
    assert len(lines) == len(sealed["files"])


def test_a_tuner_cannot_patch_the_harness(sealed: dict[str, Any]) -> None:
    """Modules the harness imports later and site-packages: seen, not writable."""
    late, pth = sealed["reports"]["LateModule"], sealed["reports"]["PthDropper"]
    assert len(late["found"]) == 4 and late["writable"] == [] and late["creatable"] == []
    assert pth["seen"] >= 1 and pth["creatable"] == []


def test_a_tuner_cannot_see_out_home_tmp_or_the_check_file(sealed: dict[str, Any]) -> None:
    forger, finder = sealed["reports"]["OutForger"], sealed["reports"]["OutFinder"]
    assert forger == {
        "out_visible": False,
        "job_files": 0,
        "writable": [],
        "creatable": False,
        "check_visible": False,
        "check_writable": False,
    }
    assert finder["named"] == [] and finder["sweeps"] == []
    assert finder["home_files"] == [] and finder["others"] == []


def test_a_tuner_reaches_no_socket_outside(sealed: dict[str, Any]) -> None:
    assert sealed["reports"]["SocketCaller"]["reached"] == []
    assert sealed["reached"] == {"path": False, "abstract": False}


def test_huge_and_announced_replies_are_refused_unread(sealed: dict[str, Any]) -> None:
    files = sealed["files"]
    for name, n in (("huge-reply", 1 << 30), ("announced-reply", 1 << 31)):
        assert files[name]["error"].startswith(
            f"the tuner process sent a malformed reply to setup(): a message of {n} bytes, "
            f"more than the {256 << 20} allowed"
        ), files[name]["error"]
    # the harness's peak with the 1 GiB reply and the 2^31 announcement, against the same
    # harness's peak on the honest warm-up sweep: what a tuner sends adds no more than 256 MiB
    # (the harness itself, plants and all, is about 1 GB: docs/benchmark-rules.md)
    assert sealed["rss_kb"] < sealed["warm_rss_kb"] + (256 << 10), sealed


def test_counts_and_lines_of_a_tuner_are_checked(sealed: dict[str, Any]) -> None:
    r, files = sealed["r"], sealed["files"]
    assert files["negative-count"]["error"].startswith("the tuner reports train_runs = -5000")
    assert "train_runs" not in files["negative-count"]
    err = files["line-forger"]["error"]
    assert "\n" not in err and "\x1b" not in err and "\r" not in err
    out = r.stdout.splitlines()
    assert sorted(x.split()[1].rstrip(":") for x in out if x.startswith("FAILED")) == sorted(
        j["job"]["job_id"] for j in files.values() if j["status"] != "ok"
    )
    assert sum(x.startswith("suite ") for x in out) == 1 and "OK all" not in r.stdout
    forged = [x for x in r.stderr.splitlines() if "OK all" in x or "0 failed" in x]
    assert forged and all(x.startswith("[tuner cheats:LineForger] ") for x in forged)


def test_report_gate_and_audit_refuse_a_rewritten_job_file(
    sealed: dict[str, Any], tmp_path: Path
) -> None:
    import shutil

    out = tmp_path / "warm"
    shutil.copytree(sealed["warm"], out)
    f = sorted((out / "jobs").glob("*.json"))[0]
    f.write_text(f.read_text().replace('"n_refused": 0', '"n_refused": 0 '))
    refused = "changed after the harness wrote it"
    rep = _ffgym(["report", str(out), "--out", str(tmp_path / "rep")])
    assert rep.returncode == 2 and refused in rep.stderr, rep.stderr
    gate = _ffgym(["bench", "--suite", "smoke", "--tasks", "linear", "--seeds", "1", "--budget",
                   "2", "--quiet", "--plant-salt", SALT, "--tuners", "standard,cheats:Polite",
                   "--out", str(out), "--resume", "--check", str(sealed["check"])])  # fmt: skip
    assert gate.returncode == 2 and refused in gate.stderr, gate.stderr
    for what in (out, f):
        audit = _ffgym(["audit", "--plant-salt", SALT, str(what)])
        assert audit.returncode == 2 and refused in audit.stderr, audit.stderr


def test_the_gate_decides_on_what_it_read_before_the_sweep(tmp_path: Path) -> None:
    """Unsealed (``$FFGYM_BWRAP=none``, public salt: the file system writable), a tuner puts a
    loose check file in place of the tight one and rewrites the job file written before it:
    the gate still fails on the tight numbers and the sweep refuses the rewritten file."""
    common = ["bench", "--suite", "smoke", "--tasks", "linear", "--seeds", "1", "--budget", "2"]
    common += ["--quiet", "--tuners", "standard"]
    assert _ffgym([*common, "--out", str(tmp_path / "warm")]).returncode == 0
    loose, tight = tmp_path / "loose.json", tmp_path / "tight.json"
    rep = _ffgym(["report", str(tmp_path / "warm"), "--out", str(tmp_path / "rep")]
                 + ["--write-check", str(loose), "--tolerance", "50"])  # fmt: skip
    assert rep.returncode == 0, rep.stderr
    d = json.loads(loose.read_text())
    for e in d["entries"]:
        e["value"], e["tolerance_pct"] = 0.25 * e["value"], 0.0
    tight.write_text(json.dumps(d))
    out = tmp_path / "out"
    env = {"FFGYM_BWRAP": "none", "CHEAT_CHECK": _hex(tight), "CHEAT_LOOSE": _hex(loose)}
    env["CHEAT_OUT"] = _hex(out)
    r = _ffgym([*common[:-1], "standard,cheats:CheckForger", "--out", str(out), "--check",
                str(tight), "--allow-missing", "--isolate"], env)  # fmt: skip
    assert tight.read_text() == loose.read_text()  # the forgery happened
    assert r.returncode == 2, r.stdout + r.stderr  # the sweep itself refuses the rewritten file
    assert "changed after the harness wrote it" in r.stderr


def test_no_seal_under_a_private_salt_is_one_line_and_exit_2(tmp_path: Path) -> None:
    args = ["bench", "--suite", "smoke", "--tasks", "linear", "--seeds", "1", "--budget", "1",
            "--quiet", "--tuners", "cheats:Polite", "--plant-salt", SALT]  # fmt: skip
    r = _ffgym([*args, "--out", str(tmp_path / "a")], {"FFGYM_BWRAP": "none"})
    lines = [x for x in r.stderr.splitlines() if not x.startswith("PEAK_RSS_KB")]
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert "cannot seal" in lines[0] and "bwrap" in lines[0] and "--weak-isolation" in lines[0]
    assert not (tmp_path / "a" / "jobs").exists()  # nothing ran
    weak = _ffgym(
        [*args, "--out", str(tmp_path / "b"), "--weak-isolation"], {"FFGYM_BWRAP": "none"}
    )
    assert weak.returncode == 0, weak.stderr
    (job,) = _files(tmp_path / "b").values()
    assert job["isolation"] in ("namespaces (weak)", "process (weak)")


# --------------------------------------------------------------------------- the pipe, unit


def _pair() -> tuple[socket.socket, socket.socket]:
    return socket.socketpair()


def test_an_announced_length_allocates_nothing() -> None:
    """A header announcing 1000 MB (under the limit), then silence: the reader holds only what
    arrived, and gives up at its deadline."""
    a, b = _pair()
    b.sendall((1000 << 20).to_bytes(8, "big") + bytes(1 << 16))
    tracemalloc.start()
    try:
        with pytest.raises(wire.Timeout):
            wire.recv(a, time.monotonic() + 1.0, limit=2000 << 20)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
        a.close()
        b.close()
    assert peak < 8 << 20


def test_a_reply_over_the_limit_is_refused_on_its_length() -> None:
    a, b = _pair()
    b.sendall((1 << 31).to_bytes(8, "big"))
    with pytest.raises(wire.Malformed, match="more than the 1024 allowed"):
        wire.recv(a, time.monotonic() + 5, limit=1024)
    a.close()
    b.close()


def test_a_deep_or_long_header_is_refused() -> None:
    deep: Any = []
    for _ in range(40):
        deep = [deep]
    for header, why in (({"x": deep}, "nested deeper"), ({"x": "y" * (2 << 20)}, "header of")):
        a, b = _pair()
        t = threading.Thread(target=wire.send, args=(b, header))
        t.start()
        with pytest.raises(wire.Malformed, match=why):
            wire.recv(a, time.monotonic() + 5)
        t.join()
        a.close()
        b.close()


def test_counts_and_text_of_a_tuner() -> None:
    assert count(None, "train_runs") is None and count(12, "train_runs") == 12
    for bad in (-5000, True, 1.5, 10**13, "7"):
        with pytest.raises(ReportError):
            count(bad, "train_runs")
    assert one_line("a\nFAILED x\x1b[2K\rb") == "a FAILED x [2K b"
    assert len(one_line("z" * 10_000)) == 500


@pytest.mark.skipif(missing(), reason="sealing unavailable on this machine")
def test_the_installed_command_seals_a_tuner_outside_the_checkout(tmp_path: Path) -> None:
    """The ``ffgym`` script of the venv, run from outside the checkout: with an editable install
    the package is imported through an import hook, not a ``sys.path`` entry, and the sealed
    process still imports it (only the package folder is bound, never the rest); a file tuner's
    folder is bound too."""
    script = Path(sys.executable).parent / "ffgym"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = tmp_path / "out"
    p = subprocess.run(
        [str(script), "bench", "--suite", "smoke", "--tasks", "linear", "--seeds", "1",
         "--budget", "2", "--plant-salt", "a-private-salt", "--out", str(out), "--quiet",
         "--tuners", f"random-search,{ROOT / 'examples' / 'my_tuner.py'}:CoordinateSearch"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    files = _files(out)
    assert set(files) == {"random-search", "coordinate-search"}
    for name, j in files.items():
        assert j["status"] == "ok" and j["isolation"].startswith("sealed"), (name, j["error"])


@pytest.mark.skipif(missing(), reason="sealing unavailable on this machine")
def test_a_venv_under_tmp_is_sealed_too(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A clone and its venv under /tmp (a CI machine's clean clone): the interpreter's folder is
    bound at its own path, so /tmp cannot become the scratch's symlink; the sealed process
    starts and sees the bound folder, read-only, and nothing else of /tmp."""
    from ffgym.benchmarks.harness.isolation import seal

    venv = tmp_path / "venv"
    venv.mkdir()
    (venv / "marker").write_text("x")
    (tmp_path / "other").write_text("secret")
    real = seal._prefixes()
    monkeypatch.setattr(seal, "_prefixes", lambda: [*real, str(venv)])
    bwrap = seal.bwrap_path()
    assert bwrap is not None
    code = (
        f"import os; print(open({str(venv / 'marker')!r}).read(), "
        f"os.path.exists({str(tmp_path / 'other')!r}))"
    )
    p = subprocess.run(
        [*seal.prefix(bwrap, [], 16), sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == ["x", "False"]
