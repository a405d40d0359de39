"""The README's promises, checked against the code: every ``mcatune`` command it shows is one the
CLI accepts, the defaults it states are the CLI's, the set-up commands are the ones CI runs, and it
sends no user to files outside the repository."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from service.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def shell_blocks(text: str) -> list[str]:
    return re.findall(r"```bash\n(.*?)```", text, flags=re.S)


def readme_commands() -> list[list[str]]:
    """Every ``mcatune ...`` invocation in the README's shell blocks, as argv lists; ``[--opt x]``
    is included, ``a | b`` alternatives of a subcommand are split, placeholders filled."""
    found: list[list[str]] = []
    for block in shell_blocks(README):
        for line in block.splitlines():
            for part in line.split("&&"):
                part = part.split("#", 1)[0].strip()
                if not part.startswith("mcatune ") or "--help" in part:
                    continue
                part = re.sub(r"\[([^\]]*)\]", r"\1", part).replace("ID", "0123abcd")
                words = shlex.split(part)[1:]
                if "|" in words:  # `studies list | show ID | resume ID`
                    head, alts = words[0], " ".join(words[1:]).split("|")
                    found += [[head, *shlex.split(a)] for a in alts]
                else:
                    found.append(words)
    return found


COMMANDS = readme_commands()


def test_the_readme_shows_the_main_commands():
    shown = {argv[0] for argv in COMMANDS}
    main = {"simulate", "tune", "sweep", "table", "studies", "worker", "serve", "analyze", "validate"}
    assert main <= shown
    assert len(COMMANDS) >= 25


@pytest.mark.parametrize("argv", COMMANDS, ids=[" ".join(a)[:60] for a in COMMANDS])
def test_every_command_the_readme_shows_is_accepted_by_the_cli(argv, capsys):
    try:
        build_parser().parse_args(argv)
    except SystemExit as exc:
        pytest.fail(f"mcatune {' '.join(argv)}: the CLI refuses it ({capsys.readouterr().err.strip()}, "
                    f"exit {exc.code})")


def test_the_backend_defaults_the_readme_states_are_the_clis():
    assert "`sequential` (the default of `worker`)" in README
    assert "`process` (the default of `tune`, `sweep` and\n  `studies resume`" in README
    parse = build_parser().parse_args
    assert parse(["worker"]).backend == "sequential"
    assert parse(["tune", "--mca", "zyro", "--budget", "10"]).backend == "process"
    assert parse(["sweep", "--mcas", "all", "--scales", "0.4", "--budget", "10"]).backend == "process"
    assert parse(["studies", "resume", "x"]).backend == "process"


def test_the_first_command_installs_into_its_own_venv_and_runs_the_main_job():
    first = shell_blocks(README)[0].strip()
    assert first.startswith("python3 -m venv .venv && . .venv/bin/activate && pip install -e . && ")
    assert first.endswith("mcatune tune --mca zyro --preset AT1 --budget 2000 --seed 0")


def test_ci_runs_the_readmes_test_command():
    test_cmd = shell_blocks(README)[1].strip()
    ci = (ROOT / ".ci" / "run").read_text()
    steps = [s.strip() for s in test_cmd.split("&&")]
    assert steps[0] == ". .venv/bin/activate"
    for step in steps[1:]:
        assert step.replace("pip install", "python -m pip install --quiet") in ci or step in ci, step


def test_the_readme_and_docs_send_no_user_outside_the_repository():
    for path in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        text = path.read_text()
        for ref in ("SPEC.md", "SPEC §", "../shared", "thesis_tables.json", "thesis.txt"):
            assert ref not in text, f"{path.name} refers to {ref}"


def test_links_in_the_readme_point_at_files_that_exist():
    for target in re.findall(r"\]\(([^)#]+)\)", README):
        if not target.startswith("http"):
            assert (ROOT / target).exists(), target


def test_skipped_service_tests_are_named_with_how_to_run_them():
    from conftest import skipped_services

    reasons = ["no PostgreSQL server (set MCATUNE_TEST_PG_URL)"] * 3 + [
        "/usr/bin/chromium is missing (apt-get install -y chromium)", "an unrelated reason"]
    pg, browser = skipped_services(reasons)
    assert pg.startswith("3 PostgreSQL tests skipped") and ".ci/postgres.sh" in pg
    assert "MCATUNE_TEST_PG_URL" in pg
    assert browser.startswith("1 browser tests skipped") and "apt-get install chromium" in browser
    assert skipped_services(["an unrelated reason"]) == []
    promise = "tests are **skipped** (pytest's summary says so, and how to provide them)"
    assert promise in " ".join(README.split())
