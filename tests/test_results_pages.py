"""The results pages and README's figures equal what their JSON in benchmarks/results/ renders now."""

import json
import re
import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks import pages  # noqa: E402
from benchmarks.pages import core  # noqa: E402
from benchmarks.pages.__main__ import main as pages_main  # noqa: E402

README = ROOT / "README.md"
RESULTS = ROOT / "benchmarks" / "results"
# the figures README states about the main job, the sampler and the test suite: each must stay marked
README_FIGURES = (
    "main_job.wall", "main_job.evaluations", "main_job.mf", "main_job.k_s", "main_job.start_mf",
    "first_hour.first_eval", "first_hour.pip_warm", "first_hour.pip_pypi", "tests.count", "tests.minutes",
    "optimiser.readme_table", "optimiser.wins", "optimiser.cec_within_2x_cmaes",
    "optimiser.cec_ahead_of_pypi",
    "optimiser.overhead_percent", "tuning.table_5_11_ge_thesis", "tuning.table_5_11_mf14",
    "live.causal_at_4ms", "live.p999_4ms", "live.worst_4ms", "live.late_realtime",
    "fidelity.default_agreement", "fidelity.cv_two_fold", "fidelity.cv_random", "fidelity.in_sample_mf_equal",
    "fidelity.thesis_drivable", "fidelity.table_5_11_drivable")


@pytest.mark.parametrize("path", core.pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_marked_span_equals_what_its_json_renders_now(path):
    text = path.read_text()
    assert text == pages.refresh(text), f"{path.relative_to(ROOT)} is stale: run python -m benchmarks.pages"


def test_readme_states_its_figures_through_the_markers():
    names = pages.names_in(README.read_text())
    missing = [n for n in README_FIGURES if n not in names]
    assert not missing, f"README no longer marks {missing}"


def test_readme_main_job_figures_are_the_json_values_rounded_as_printed():
    tune = json.loads((RESULTS / "main_job.json").read_text())["tune"]["after"]
    text = README.read_text()

    def shown(name):
        return re.search(rf"<!-- {re.escape(name)} -->(.*?)<!-- /{re.escape(name)} -->", text)[1]

    assert shown("main_job.wall") == f"{tune['wall_s']:.0f}"
    assert shown("main_job.mf") == str(tune["best"]["MF"])
    assert float(shown("main_job.k_s")) == pytest.approx(tune["best"]["k_S"], abs=5e-4)
    assert shown("main_job.start_mf") == str(tune["start_point"]["MF"])


def test_every_rendering_is_shown_somewhere_and_check_passes(capsys):
    used = {n for p in core.pages() for n in pages.names_in(p.read_text())}
    assert set(pages.REGISTRY) <= used
    assert pages_main(["--check"]) == 0


def test_a_changed_json_makes_the_page_stale(tmp_path):
    results = tmp_path / "results"
    shutil.copytree(RESULTS, results)
    doc = json.loads((results / "simulate.json").read_text())
    doc["mcas"]["CLRN"]["after_ms"] = 9.87
    (results / "simulate.json").write_text(json.dumps(doc))
    page = (ROOT / "docs" / "results" / "speed.md").read_text()
    new = pages.refresh(page, results)
    assert new != page and "**9.87**" in new
    assert pages.render("speed.clrn_ms", results) == "9.87"


def test_refresh_rewrites_only_inside_the_markers_and_keeps_them():
    text = "before <!-- main_job.wall -->999<!-- /main_job.wall --> after\n<!-- optimiser.wins -->\nold\n" \
           "<!-- /optimiser.wins -->"
    new = pages.refresh(text)
    assert new.startswith("before <!-- main_job.wall -->") and " after\n" in new
    assert "999" not in new and "old" not in new
    assert pages.refresh(new) == new


def test_an_unknown_marker_or_a_missing_file_is_an_error_naming_it(tmp_path):
    with pytest.raises(pages.PageError, match="no_such.table"):
        pages.refresh("<!-- no_such.table -->x<!-- /no_such.table -->")
    with pytest.raises(pages.PageError, match="simulate.json"):
        pages.render("speed.simulate", tmp_path)


def test_pages_carry_no_session_history():
    for path in [ROOT / "benchmarks" / "RESULTS.md", *sorted((ROOT / "docs" / "results").glob("*.md"))]:
        text = path.read_text()
        assert not re.search(r"\bsessions?\b", text, re.IGNORECASE), path.name
        assert "superseded" not in text.lower(), path.name


def test_results_files_have_stable_names_and_are_cited():
    """No session number, version suffix or baseline commit in a file's name; each is cited by a page."""
    cited = "\n".join(p.read_text() for p in core.pages())
    cited += "\n".join(f for r in core.REGISTRY.values() for f in r.files)
    for path in sorted(RESULTS.iterdir()):
        assert not re.search(r"_s\d+(_|$)|_v\d+(_|$)|_vs_|_[0-9a-f]{7,40}$", path.stem), path.name
        assert path.name in cited, f"{path.name} is cited by no page (superseded? delete it: git keeps it)"


def test_a_benchmarks_machine_and_file_render_on_a_page(tmp_path, capsys):
    """What ``benchmarks/provenance.py`` writes (machine fields, the file printed and written) is what the
    pages read: the command and every machine field appear in the provenance lines."""
    from benchmarks.provenance import machine_info, write_result

    m = machine_info("a box shared with other jobs", loadavg_start=[1.5, 0.5, 0.25])
    out = tmp_path / "result.json"
    write_result({"benchmark": "x", "command": "python benchmarks/x.py", "machine": m}, out)
    assert capsys.readouterr().out == out.read_text()
    assert core.provenance(json.loads(out.read_text())) == (
        "- command: python benchmarks/x.py\n"
        f"- machine: {m['nproc']} cores, {m['cpu']}, Python {m['python']}, load average 1.5, "
        "a box shared with other jobs")
