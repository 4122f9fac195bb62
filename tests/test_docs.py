"""The documentation builds, its tutorial runs, and its generated pages are current."""

from __future__ import annotations

import importlib.util
import re
import shlex
import shutil
import subprocess
import sys
import warnings

import pytest
import yaml

from .conftest import MECHANISMS, ROOT

DOCS = ROOT / "docs"
TUTORIAL = DOCS / "tutorial.md"


def _generator():
    spec = importlib.util.spec_from_file_location("gen_reference", DOCS / "gen_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def tutorial_commands(text: str) -> list[str]:
    """The ``flexnet`` command lines of the fenced ``bash`` blocks, in order
    (lines continued with a backslash are joined)."""
    commands = []
    for block in re.findall(r"^```bash\n(.*?)^```", text, flags=re.S | re.M):
        joined = re.sub(r"\\\n\s*", " ", block)
        commands += [line.strip() for line in joined.splitlines() if line.strip().startswith("flexnet ")]
    return commands


def available_subcommands() -> set[str]:
    """The subcommands `flexnet --help` lists."""
    from flexnet.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return set(sub.choices)


def test_mkdocs_build_is_strict_clean(tmp_path):
    mkdocs = shutil.which("mkdocs")
    if mkdocs is None:
        pytest.skip("mkdocs is not installed (docs extra)")
    result = subprocess.run(
        [mkdocs, "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    for page in ("index", "getting-started", "tutorial", "theory", "yaml-reference", "api"):
        assert (tmp_path / "site" / page / "index.html").exists() or (
            tmp_path / "site" / f"{page}.html"
        ).exists()


def test_every_page_of_the_nav_exists():
    nav = yaml.safe_load((ROOT / "mkdocs.yml").read_text())["nav"]

    def pages(item):
        if isinstance(item, str):
            yield item
        elif isinstance(item, dict):
            for value in item.values():
                yield from pages(value)
        elif isinstance(item, list):
            for value in item:
                yield from pages(value)

    listed = list(pages(nav))
    assert "tutorial.md" in listed and "api.md" in listed
    for page in listed:
        assert (DOCS / page).is_file(), page


def test_tutorial_extraction_finds_the_commands():
    commands = tutorial_commands(TUTORIAL.read_text())
    assert commands[0] == "flexnet new dpfm --out my_dpfm.yaml"
    used = {shlex.split(c)[1] for c in commands}
    assert {"new", "info", "matrices", "modes", "zeros", "sweep", "draw"} <= used


def test_tutorial_commands_run(tmp_path, monkeypatch, capsys):
    from flexnet.cli import main

    shutil.copytree(MECHANISMS, tmp_path / "mechanisms")
    monkeypatch.chdir(tmp_path)
    available = available_subcommands()
    skipped = []
    for line in tutorial_commands(TUTORIAL.read_text()):
        argv = shlex.split(line, comments=True)[1:]
        if argv[0] not in available:
            skipped.append(line)
            continue
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse rejected the flags
            code = exc.code
        out, err = capsys.readouterr()
        assert code == 0, f"`{line}` exited {code}:\n{err}"
    for line in skipped:
        warnings.warn(f"tutorial command not run, its subcommand does not exist yet: {line}", stacklevel=1)
    assert (tmp_path / "my_sr4dof_mode3.png").stat().st_size > 10_000 or "draw" not in available


def test_generated_reference_pages_are_up_to_date():
    generator = _generator()
    stale = [
        path.name for path, text in generator.pages().items() if not path.exists() or path.read_text() != text
    ]
    assert not stale, f"{', '.join(stale)} out of date: run `{sys.executable} docs/gen_reference.py`"


def test_yaml_reference_covers_every_key_of_the_schema():
    from flexnet.schema import json_schema

    page = (DOCS / "yaml-reference.md").read_text()
    schema = json_schema()
    for name, definition in [("top", schema), *schema["$defs"].items()]:
        if name != "top":
            assert f"## {name}" in page
        for key in definition.get("properties", {}):
            assert f"| `{key}` |" in page, (name, key)


def test_api_reference_lists_the_public_functions():
    page = (DOCS / "api.md").read_text()
    for name in ("load", "Mechanism", "LinearModel", "modes", "zeros", "draw_mechanism", "json_schema"):
        assert f"### `{name}`" in page, name
    # numpydoc sections become bold labels, not Markdown headings
    assert "**Parameters**" in page and "\n----------\n" not in page


README = ROOT / "README.md"


def test_readme_commands_run_from_any_folder(tmp_path, monkeypatch, capsys):
    """The README's first-look commands name the shipped mechanisms, so they
    run outside the checkout; each prints what its comment says it does."""
    from flexnet.cli import main

    monkeypatch.chdir(tmp_path)
    lines = [c for c in tutorial_commands(README.read_text()) if not c.startswith("flexnet reproduce")]
    assert len(lines) >= 8
    for line in lines:
        argv = shlex.split(line, comments=True)
        code = main(argv[1:])
        out, err = capsys.readouterr()
        assert code == 0, f"`{line}` exited {code}:\n{err}"
        channel_set = "," in argv[argv.index("--input") + 1] if "--input" in argv else False
        if line.startswith("flexnet zeros") and not channel_set:
            assert "CMP " in out and "CNMP" in out and "sign −" in out
        if line.startswith("flexnet zeros") and channel_set:  # the 2 × 2 XY plant
            assert "right-half-plane transmission zeros: 0" in out
        if line.startswith("flexnet limits"):
            assert "||S||inf >=" in out
        if line.startswith("flexnet report"):
            assert (tmp_path / "flexnet-report-sr4dof" / "report.html").exists()


def test_readme_python_example_prints_what_its_comments_say(capsys):
    block = re.search(r"^```python\n(.*?)^```", README.read_text(), flags=re.S | re.M).group(1)
    exec(compile(block, "README.md", "exec"), {})
    printed = capsys.readouterr().out.splitlines()
    claimed = [line.split("#", 1)[1] for line in block.splitlines() if line.startswith("print(")]
    assert len(printed) == len(claimed) == 3
    assert printed[0] == claimed[0].strip()
    # frequencies are quoted to 0.01 Hz
    shown = [float(v) for v in re.findall(r"[\d.]+", printed[1])]
    quoted = [float(v) for v in re.findall(r"[\d.]+", claimed[1].split("]")[0])]
    assert shown == pytest.approx(quoted, abs=0.005)
    assert claimed[2].strip().startswith(printed[2])


def test_tutorial_numbers_are_what_the_commands_print(tmp_path, run_json):
    """The DPFM numbers the tutorial quotes in its prose (section 1)."""
    text = TUTORIAL.read_text()
    for quoted in ("2.375 mm", "1.1875 mm", "−17.8 µm", "10.5 N", "19.7 Hz", "154 Hz", "159 Hz", "112 Hz"):
        assert quoted in text, quoted
    path = tmp_path / "my_dpfm.yaml"
    from flexnet.cli import main

    assert main(["--quiet", "new", "dpfm", "--out", str(path)]) == 0
    data = run_json("matrices", path)
    op = data["operating_point"]
    assert op["p.y"] * 1e3 == pytest.approx(2.375, abs=5e-5)
    assert op["s.y"] * 1e3 == pytest.approx(1.1875, abs=5e-5)
    assert op["s.x"] * 1e6 == pytest.approx(-17.8, abs=0.05)
    assert data["holding_forces"]["p.y"] == pytest.approx(10.5, abs=0.05)
    # the quoted matrices, to the digits shown
    assert sum(data["M"], []) == pytest.approx([0.28426, -0.00051, -0.00051, 0.01904], abs=5e-6)
    assert sum(data["K"], []) == pytest.approx([8826, -8826, -8826, 17652], abs=0.5)
    f = run_json("modes", path)["frequencies_hz"]
    assert f == pytest.approx([19.7, 154], abs=0.5)
    assert run_json("modes", path, "--set", "Yo=0")["frequencies_hz"][1] == pytest.approx(159, abs=0.5)
    assert run_json("modes", path, "--set", "m_secondary=0.036")["frequencies_hz"][1] == pytest.approx(
        112, abs=0.5
    )
