"""The README's measured tables are what their kept result files give (bench/tables.py): the check passes on the
repository and fails on a planted stale number, a table in no block, a typed table that does not say so, and a
kept study whose data today's defaults would render otherwise."""

import importlib.util
import json
import shutil

from conftest import ROOT, docs_text

from clearstereo.provenance import provenance
from clearstereo.study.config import load_study
from clearstereo.study.report import identity
from clearstereo.study.run import Study

spec = importlib.util.spec_from_file_location("tables", ROOT / "bench" / "tables.py")
tables = importlib.util.module_from_spec(spec)
spec.loader.exec_module(tables)


def test_every_table_in_the_docs_is_what_its_kept_file_gives():
    assert [p for path in tables.docs() for p in tables.problems(path)] == []
    assert docs_text().count("<!-- table ") >= 4  # the studies' and the benches' tables are generated, not typed


def test_a_stale_number_a_loose_table_and_an_unmarked_typed_table_are_found(tmp_path):
    readme = tmp_path / "speed.md"
    text = (ROOT / "docs" / "speed.md").read_text()
    row = next(line for line in text.splitlines() if line.startswith("| 1,000 | "))  # the scale table's first row
    cells = row.split(" | ")
    planted = " | ".join([cells[0], f"{float(cells[1]) + 0.1:.1f}", *cells[2:]])
    readme.write_text(text.replace(row, planted))
    found = tables.problems(readme, ROOT)
    assert len(found) == 1 and "differs from bench/results/2026-12-24/scale.json" in found[0] and planted in found[0], found

    readme.write_text(text + "\n| a | table |\n|---|---|\n| typed | 1.0 |\n")
    found = tables.problems(readme, ROOT)
    assert len(found) == 1 and "a table in no block" in found[0], found

    typed = "*Typed from a run at commit 0123abc; its result file was not kept, so this table is not regenerated.*\n"
    text += f"\n<!-- typed as-of=0123abc -->\n| a | table |\n|---|---|\n| typed | 1.0 |\n\n{typed}<!-- /typed -->\n"
    readme.write_text(text)
    assert tables.problems(readme, ROOT) == []
    readme.write_text(text.replace(typed, ""))
    found = tables.problems(readme, ROOT)
    assert len(found) == 1 and "a typed table ends with the line saying so" in found[0], found
    assert tables.rewrite(readme, ROOT) and tables.problems(readme, ROOT) == []  # the tool writes the line back


def _kept_study(root, out):
    """A kept study result as the report writes it, for configs/study_tiny.yaml, with made-up numbers."""
    shutil.copytree(ROOT / "configs", root / "configs")
    cfg, base = load_study(root / "configs" / "study_tiny.yaml")
    arm = {"mean": 1.5, "sd": 0.25, "n": 2, "values": {"0": 1.25, "1": 1.75}}
    entry = {
        "arms": {"control": arm, "treatment": {**arm, "mean": 1.0}},
        "vs_control": {
            "treatment": {"delta": -0.5, "spread": 0.25, "beyond_spread": True, "paired": {"mean": -0.5, "sd": 0.1, "seeds": [0, 1]}}
        },
    }
    rec = {
        "control": "control",
        "provenance": provenance(),
        "identity": identity(Study(cfg, base, out, progress=False)),
        "out": str(out),
        "summary": {"clearstereo=heldout": {"first/All": {"epe": entry}}},
    }
    (root / "kept.json").write_text(json.dumps(rec))
    return rec


def test_a_kept_study_is_stale_when_todays_defaults_would_render_its_data_otherwise(tmp_path):
    root = tmp_path / "repo"
    rec = _kept_study(root, tmp_path / "out")
    marker = "<!-- table study kept.json study=configs/study_tiny.yaml arms=control,treatment delta=treatment sets=heldout regions=first/All metrics=epe -->"
    readme = root / "README.md"
    readme.write_text(f"# x\n\n{marker}\n<!-- /table -->\n")
    tables.rewrite(readme, root)
    body = readme.read_text()
    assert "| heldout | first/All | EPE | 1.50 ± 0.25 | 1.00 ± 0.25 | -0.50 (0.25) **beyond**; paired -0.50 ± 0.10 |" in body
    assert f"commit {rec['provenance']['code']['commit'][:10]}" in body if rec["provenance"]["code"]["commit"] else "measured at" in body
    assert tables.problems(readme, root) == []

    rec["identity"]["data"]["glass"] = "0123456789abcdef"  # as if the glass set had been rendered with other defaults
    (root / "kept.json").write_text(json.dumps(rec))
    found = tables.problems(readme, root)
    assert len(found) == 1 and "kept.json is stale: today's defaults would change data glass" in found[0], found
    readme.write_text(body.replace(marker, marker.replace(" -->", " stale-ok -->")))
    tables.rewrite(readme, root)
    assert tables.problems(readme, root) == []
    assert "today's defaults would change data glass.*" in readme.read_text()


def test_keep_summarises_a_set_again_without_an_outlier_and_names_a_folder_that_is_no_study(tmp_path):
    """keep --without: the per-image means of the other samples, as the study's report summarises them."""
    import pytest

    cfg, base = load_study(ROOT / "configs" / "study_tiny.yaml")
    study = Study(cfg, base, tmp_path / "study", progress=False)
    epe = {
        ("control", 0): [1.0, 2.0, 9.0],
        ("control", 1): [1.5, 2.5, 9.0],
        ("treatment", 0): [0.5, 1.5, 3.0],
        ("treatment", 1): [1.0, 1.0, 3.0],
    }
    runs = []
    for run in study.runs:
        rows = [{"name": f"00000{i}", "first/All": {"epe": e, "bad2": 10 * e}} for i, e in enumerate(epe[run.arm.name, run.seed])]
        runs.append({"arm": run.arm.name, "seed": run.seed, "results": [{"set": "clearstereo=heldout", "per_image": rows, "summary": {}}]})
    (tmp_path / "study").mkdir()
    (tmp_path / "study" / "study.json").write_text(json.dumps({"control": "control", "identity": {}, "summary": {}, "runs": runs}))
    dest = tmp_path / "kept.json"
    tables.keep(tmp_path / "study", dest, ROOT / "configs" / "study_tiny.yaml", ["heldout:000002"])
    rec = json.loads(dest.read_text())
    e = rec["summary"]["clearstereo=heldout without 000002"]["first/All"]["epe"]
    assert e["arms"]["control"]["values"] == {"0": 1.5, "1": 2.0} and e["arms"]["treatment"]["mean"] == 1.0
    assert e["vs_control"]["treatment"]["delta"] == pytest.approx(-0.75) and e["vs_control"]["treatment"]["paired"]["sd"] == pytest.approx(
        0.5 / 2**0.5
    )
    assert all("per_image" not in r for run in rec["runs"] for r in run["results"])
    with pytest.raises(SystemExit, match="has no set clearstereo=heldout holding 000009"):
        tables.keep(tmp_path / "study", dest, ROOT / "configs" / "study_tiny.yaml", ["heldout:000009"])
    with pytest.raises(SystemExit, match="nothing.*study.json not found"):
        tables.keep(tmp_path / "nothing", dest, ROOT / "configs" / "study_tiny.yaml")


def test_the_bench_tables_say_what_their_files_hold():
    """stages (render_bench), quality (quality_bench) and agreement (backend_agreement) from made-up files."""
    stages = {k: 1.0 for k in tables.STAGE_NAMES}
    run = {"stages_s": stages, "pair_s": 20.0, "pair_s_each": [10.0, 30.0], "pairs_per_hour": 180.0}
    rec = {
        "results": [
            {"size": "960x540", "render": {"old": {**run, "pair_s": 40.0, "pair_s_each": [30.0, 50.0], "pairs_per_hour": 90.0}, "new": run}}
        ]
    }
    text = tables.stages_table(rec, {"configs": "old,new", "base": "old", "label:old": "before"})
    assert "| stage | before | new |" in text and "| pairs an hour | 90 | 180 |" in text
    assert (
        "| pairs an hour against before | **1.00x** (scene by scene 1.00-1.00, 1.00 ± 0.00) | **2.00x** (scene by scene 1.67-3.00, 2.33 ± 0.94) |"
        in text
    )

    def row(psnr, warp, seconds):
        return {
            "glass": {"psnr": sum(psnr) / 2, "ssim": 0.5, "images": 2, "psnr_per_scene": psnr},
            "metal": {"psnr": 30.0, "ssim": 0.5, "images": 1, "psnr_per_scene": [30.0]},
            "lr_warp_error": sum(warp) / 2,
            "lr_warp_error_per_scene": warp,
            "seconds_per_pair": seconds,
        }

    rec = {"scenes": 2, "results": {"a": row([30.0, 32.0], [0.004, 0.004], 40.0), "b": row([31.0, 34.0], [0.003, 0.004], 20.0)}}
    text = tables.quality_table(rec, {"configs": "a,b", "base": "a", "columns": "glass,metal", "unit": "rooms"})
    assert "| configuration | glass | metal (1 rooms) | L-R warp error | s a pair |" in text
    assert "| b | 32.50 dB (+1.50 ± 0.71) | 30.00 dB (+0.00 ± 0.00) | 0.00350 (-0.50 ± 0.71 ×10⁻³) | 20.00 |" in text
    for r, ratios in zip(rec["results"].values(), ([0.5, 0.7], [0.9, 1.1])):  # a file with the detail kept
        r.update(fine_power_ratio=sum(ratios) / 2, fine_power_ratio_per_scene=ratios)
    text = tables.quality_table(rec, {"configs": "a,b", "columns": "glass"})
    assert "| L-R warp error | fine detail (of the reference's) | s a pair |" in text and "| 0.00350 | 1.00 (0.90-1.10) | 20.00 |" in text

    def agreed(median, largest):
        keys = ("difference", "noise", "difference_trimmed", "noise_trimmed")
        return {f"{stat}_{k}": v * (1 + n) for n, k in enumerate(keys) for stat, v in (("median", median), ("max", largest))}

    rec = {"scenes": [{"whole": {}, "class3": {}}, {"whole": {}}], "summary": {"whole": agreed(0.05, 0.09), "class3": agreed(0.1, 0.1)}}
    text = tables.agreement_table(rec, {})
    assert "| whole image | 2 | 5.0 % | 9.0 % | 15.0 % | 27.0 % | 10.0 / 18.0 % | 20.0 / 36.0 % |" in text
    assert "| 3 glass | 1 | 10.0 % | 10.0 % |" in text and "glossy" not in text
