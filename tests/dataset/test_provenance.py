"""A dataset holds only its own samples, each rendered once (issue 44, items 4 and 5): --overwrite replaces the
whole dataset, a copy or another dataset's sample is BAD with the reason, a grow never counts one as done, and
two runs into one folder split its samples."""

import json
import re
import shutil
import signal
import subprocess
import sys
import time

from conftest import ROOT, run_cli

TINY = ["--preset", "tiny", "--spp", "8", "--quiet"]
OTHER = ["--preset", "tiny", "--seed", "5", "--spp", "8", "--quiet"]  # another dataset: another seed


def _meta(out, i):
    return json.loads((out / "scenes" / f"{i:06d}" / "meta.json").read_text())


def test_overwrite_replaces_the_whole_dataset(tmp_path):
    out = tmp_path / "D"
    assert run_cli("render", *TINY, "--num-scenes", 4, "--out", out).returncode == 0
    res = run_cli("render", *OTHER, "--num-scenes", 2, "--overwrite", "--out", out)
    assert res.returncode == 0 and "2 of 2 present" in res.stderr, res.stderr
    assert sorted(p.name for p in (out / "scenes").iterdir()) == ["000000", "000001"]  # the old 2 and 3 are gone
    assert run_cli("check", out).returncode == 0
    grow = run_cli("render", *OTHER, "--num-scenes", 4, "--out", out)
    assert grow.returncode == 0 and "2 already done, 2 to render" in grow.stderr, grow.stderr
    assert [_meta(out, i)["dataset_seed"] for i in range(4)] == [5] * 4


def test_a_copied_sample_is_bad_and_a_grow_renders_its_index(tmp_path):
    out = tmp_path / "D"
    assert run_cli("render", *TINY, "--num-scenes", 2, "--out", out).returncode == 0
    shutil.copytree(out / "scenes" / "000001", out / "scenes" / "000003")
    res = run_cli("check", out)
    assert res.returncode == 1 and "BAD 000003: meta.json: sample 000001 of its dataset, in folder 000003 (a copy?)" in res.stdout
    grow = run_cli("render", *TINY, "--num-scenes", 4, "--out", out)
    assert grow.returncode == 0 and "2 already done, 2 to render" in grow.stderr, grow.stderr
    assert _meta(out, 3)["index"] == 3 and run_cli("check", out).returncode == 0


def test_a_killed_overwrite_leaves_no_old_sample_to_adopt(tmp_path):
    """Killed after its first new sample, an --overwrite leaves the old dataset's other samples on disk: check
    names them as another dataset's, and the next run renders them again rather than adopting them."""
    out = tmp_path / "D"
    assert run_cli("render", *TINY, "--num-scenes", 4, "--out", out).returncode == 0
    cmd = [sys.executable, "-m", "clearstereo", "render", *OTHER, "--num-scenes", "4", "--overwrite", "--out", str(out)]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        try:
            if _meta(out, 0)["dataset_seed"] == 5:
                break
        except (OSError, ValueError):
            pass
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    here = [i for i in range(4) if (out / "scenes" / f"{i:06d}" / "meta.json").is_file()]  # one may be mid-swap
    old = [i for i in here if _meta(out, i)["dataset_seed"] == 0]
    assert old, "the kill should land before the last sample"
    res = run_cli("check", out)
    assert res.returncode == 1 and f"BAD {old[0]:06d}: meta.json: made with dataset seed 0, the manifest's is 5" in res.stdout, res.stdout
    again = run_cli("render", *OTHER, "--num-scenes", 4, "--out", out)
    todo = 4 - len(here) + len(old)
    assert again.returncode == 0 and f"{4 - todo} already done, {todo} to render" in again.stderr, again.stderr
    assert [_meta(out, i)["dataset_seed"] for i in range(4)] == [5] * 4 and run_cli("check", out).returncode == 0


def test_two_runs_into_one_folder_split_the_work_and_a_dead_claimant_is_taken_over(tmp_path):
    out = tmp_path / "D"
    cmd = [sys.executable, "-m", "clearstereo", "render", *TINY, "--num-scenes", 10, "--out", str(out)]
    cmd = [str(a) for a in cmd]
    procs = [subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    errs = [p.communicate(timeout=300)[1] for p in procs]
    assert all(p.returncode == 0 for p in procs), errs
    rendered = [int(re.search(r"done: rendered (\d+) samples", e).group(1)) for e in errs]
    assert sum(rendered) == 10, (rendered, errs)  # every sample rendered once, by one of the two
    assert run_cli("check", out).returncode == 0
    # a claimant killed while it renders: its claim dies with it, the next run takes the sample over
    from clearstereo.dataset.claims import try_claim

    holder = subprocess.Popen(
        [sys.executable, "-c", f"import sys, time; from clearstereo.dataset.claims import try_claim; c = try_claim({str(out)!r}, 10); print('held', flush=True); time.sleep(60)"],
        cwd=ROOT, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert holder.stdout.readline().strip() == "held"
    assert try_claim(out, 10) is None  # held by a live process
    holder.kill()
    holder.wait()
    claim = try_claim(out, 10)
    assert claim is not None  # freed by its death
    claim.release()
    grow = run_cli("render", *TINY, "--num-scenes", 11, "--out", out)
    assert grow.returncode == 0 and "10 already done, 1 to render" in grow.stderr and "done: rendered 1 samples" in grow.stderr, grow.stderr


def test_a_sample_of_the_same_seed_made_with_other_options_is_bad(tmp_path):
    """Same preset, same seed, another option (the spp): only the config hash tells the samples apart."""
    out, other = tmp_path / "D", tmp_path / "E"
    assert run_cli("render", *TINY, "--num-scenes", 2, "--out", out).returncode == 0
    assert run_cli("render", "--preset", "tiny", "--spp", "4", "--quiet", "--num-scenes", 3, "--out", other).returncode == 0
    shutil.copytree(other / "scenes" / "000002", out / "scenes" / "000002")
    assert (
        _meta(out, 2)["config_sha256"] != _meta(out, 1)["config_sha256"] and _meta(out, 2)["dataset_seed"] == _meta(out, 1)["dataset_seed"]
    )
    res = run_cli("check", out)
    assert res.returncode == 1 and re.search(r"BAD 000002: meta.json: made with config \w+, the manifest's is \w+", res.stdout), res.stdout
    grow = run_cli("render", *TINY, "--num-scenes", 3, "--out", out)
    assert grow.returncode == 0 and "2 already done, 1 to render" in grow.stderr, grow.stderr
    assert run_cli("check", out).returncode == 0
