"""The reference data ships with the repository, complete; a missing data set fails here, loudly.

The repository's copy alone (``merged_sources(shared=None)``) must hold every data set: the
official labs in ciberrato_gym/mazes, and reference/{reference-traces,reference-outputs,
reference-logs}. Every file their READMEs and the trace headers name must be there. The view the
other tests read (conftest's ``REFERENCE_DIR``) holds all of it, plus a team folder's newer files.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from conftest import (
    LABS_DIR,
    REFERENCE_DIR,
    REPO_DATA_SETS,
    REPO_DIR,
    build_reference_view,
    file_id,
    merged_sources,
    shared_files,
)

REPO = merged_sources(shared=None)  # the repository's files only, relative path → file
REFERENCE = REPO_DIR / "reference"  # the READMEs' paths are relative to it (reference/labs → the mazes)

# The official file names of each lab folder (the Labs/ folders of the official tools).
CHALLENGES = {
    "rmi-2122": ["C1", "C2", "C3", "C4", "C5"],
    "rmi-2223": ["C1", "C2", "C2a", "C3", "C4", "C4XL"],
    "rmi-2324": ["C1", "C2", "C3", "C4"],
    "rmi-2425": ["C1", "C2", "C3", "C4"],
}
EXTRA_FILES = {
    "rmi-2122": ["C2-lab-min", "C2-config-min", "C3-lab-min", "C3-config-min", "C3-lab-2"],
    "rmi-2324": ["C1a-lab", "C2-lab-min", "C2-config-min", "C3-lab-min", "C3-config-min"],
}
SEED_MAZES = [f"seed-c4/C4_maze_{k}.xml" for k in range(1, 5)]


def official_lab_files() -> list[str]:
    names = [
        f"{year}/{c}-{kind}.xml" for year, cs in CHALLENGES.items() for c in cs for kind in ("lab", "grid", "config")
    ]
    return names + [f"{year}/{name}.xml" for year, extra in EXTRA_FILES.items() for name in extra] + SEED_MAZES


def readme_table_files(readme: Path, column: int) -> list[str]:
    """The cells of one column of a README's markdown table, below its header row."""
    rows = [line.split("|")[1:-1] for line in readme.read_text().splitlines() if line.startswith("|")]
    return [cells[column].strip() for cells in rows[2:]]


def trace_headers() -> dict[str, dict]:
    return {rel: json.loads(p.read_text().splitlines()[0]) for rel, p in REPO.items() if rel.endswith(".jsonl")}


@pytest.mark.parametrize("name", list(REPO_DATA_SETS))
def test_each_data_set_is_in_the_repository(name: str) -> None:
    files = [rel for rel in REPO if rel.startswith(name + "/")]
    assert REPO_DATA_SETS[name].is_dir(), f"{REPO_DATA_SETS[name]} is missing"
    assert f"{name}/README.md" in REPO, f"{name} has no README (provenance)"
    assert len(files) >= 5, f"{name}: only {files}"


def test_every_official_lab_grid_and_config_is_shipped() -> None:
    missing = [name for name in official_lab_files() if f"labs/{name}" not in REPO]
    assert not missing, f"missing from ciberrato_gym/mazes: {missing}"


def test_the_generated_mazes_are_not_reference_data() -> None:
    assert not [rel for rel in REPO if rel.startswith("labs/generated/")]
    assert not [p for p in shared_files("labs/**/*.xml") if "generated" in p.parts]


def test_every_file_the_trace_headers_name_is_shipped() -> None:
    headers = trace_headers()
    assert len(headers) >= 11, "the reference traces are missing"
    for rel, header in headers.items():
        assert f"labs/{header['lab']}" in REPO and f"labs/{header['grid']}" in REPO, rel
        assert f"reference-traces/{header['param']}" in REPO, rel


def test_every_file_the_outputs_readme_names_is_shipped() -> None:
    readme = REFERENCE / "reference-outputs" / "README.md"
    outputs = readme_table_files(readme, 0)
    assert len(outputs) >= 17
    for column in (1, 2, 3):  # lab, grid, param: relative to reference/ (labs → ciberrato_gym/mazes)
        for rel in readme_table_files(readme, column):
            assert (REFERENCE / rel).is_file(), f"{readme.name} names {rel}, which is not shipped"
    assert {f"reference-outputs/{name}" for name in outputs} <= set(REPO)
    assert "reference-outputs/rmi-2425-C4-short.log" in REPO  # the example log (spec §10)


def test_every_log_the_logs_readme_names_is_shipped() -> None:
    readme = REFERENCE / "reference-logs" / "README.md"
    logs = readme_table_files(readme, 0)
    assert len(logs) >= 5
    assert {f"reference-logs/{name}" for name in logs} | {"reference-logs/nonoise_600.xml"} <= set(REPO)
    for cell in readme_table_files(readme, 1):  # "rmi-2122/C4-lab.xml, C4-grid.xml"
        lab, grid = (part.strip() for part in cell.split(","))
        assert (REFERENCE / "labs" / lab).is_file() and (REFERENCE / "labs" / lab).with_name(grid).is_file()


def test_reference_labs_is_the_mazes_folder_not_a_copy() -> None:
    assert (REFERENCE / "labs").resolve() == REPO_DATA_SETS["labs"].resolve()


def test_the_view_holds_every_repository_file() -> None:
    absent = [rel for rel in REPO if not (REFERENCE_DIR / rel).is_file()]
    assert not absent
    assert (LABS_DIR / "rmi-2425" / "C4-lab.xml").is_file()


def test_the_team_folder_adds_and_overrides_by_relative_path(tmp_path: Path) -> None:
    team = tmp_path / "shared"
    (team / "reference-traces").mkdir(parents=True)
    (team / "reference-traces" / "new_nonoise.jsonl").write_text("{}\n")
    (team / "reference-outputs").mkdir()
    (team / "reference-outputs" / "README.md").write_text("newer\n")
    (team / "labs" / "seed-c4-mazes").mkdir(parents=True)
    (team / "labs" / "seed-c4-mazes" / "C4_maze_1.xml").write_text("<Lab/>\n")
    (team / "spec").mkdir()
    (team / "spec" / "notes.md").write_text("not a data set\n")
    merged = merged_sources(team)
    assert merged["reference-traces/new_nonoise.jsonl"] == team / "reference-traces" / "new_nonoise.jsonl"
    assert merged["reference-outputs/README.md"] == team / "reference-outputs" / "README.md"
    assert merged["labs/seed-c4/C4_maze_1.xml"] == team / "labs" / "seed-c4-mazes" / "C4_maze_1.xml"
    assert merged["labs/rmi-2425/C4-lab.xml"] == REPO["labs/rmi-2425/C4-lab.xml"]  # kept from the repository
    assert not [rel for rel in merged if rel.startswith(("spec/", "labs/seed-c4-mazes/"))]
    view = build_reference_view(merged)
    assert (view / "reference-outputs" / "README.md").read_text() == "newer\n"
    assert (view / "labs" / "seed-c4-mazes" / "C4_maze_1.xml").read_text() == "<Lab/>\n"  # the team's name works too


def test_file_ids_name_the_path_in_the_view() -> None:
    assert file_id(LABS_DIR / "rmi-2425" / "C4-lab.xml") == "labs/rmi-2425/C4-lab.xml"
    seeds = [file_id(p) for p in shared_files("labs/seed*/*.xml")]
    assert seeds == [f"labs/{name}" for name in SEED_MAZES]  # listed once, under the repository's name


def test_the_readmes_point_at_the_repository_not_a_folder_beside_it() -> None:
    texts = {
        p: p.read_text() for p in [REPO_DIR / "README.md", *REPO_DIR.glob("docs/*.md"), *REFERENCE.glob("*/README.md")]
    }
    offenders = [str(p.relative_to(REPO_DIR)) for p, text in texts.items() if re.search(r"\.\./shared|shared/", text)]
    assert not offenders
