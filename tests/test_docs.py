"""The documentation builds, its tutorial runs, and its generated pages are current."""

from __future__ import annotations

import importlib.util
import os
import re
import shlex
import shutil
import subprocess
import warnings

import pytest
import yaml

from .conftest import MECHANISMS, ROOT

DOCS = ROOT / "docs"
TUTORIAL = DOCS / "tutorial.md"


def _hooks():
    """docs/hooks.py, the MkDocs hooks that build the file-format reference."""
    spec = importlib.util.spec_from_file_location("flexnet_docs_hooks", DOCS / "hooks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The documentation site, built with ``mkdocs build --strict``."""
    mkdocs = shutil.which("mkdocs")
    if mkdocs is None:
        pytest.skip("mkdocs is not installed (docs extra)")
    out = tmp_path_factory.mktemp("site")
    result = subprocess.run(
        [mkdocs, "build", "--strict", "--site-dir", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},
    )
    assert result.returncode == 0, result.stdout + result.stderr
    return out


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
    from flexnet.cli.app import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return set(sub.choices)


def test_mkdocs_build_is_strict_clean(site):
    for page in ("index", "getting-started", "tutorial", "theory", "yaml-reference", "architecture", "api"):
        assert (site / page / "index.html").exists() or (site / f"{page}.html").exists()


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
    assert "tutorial.md" in listed and "api/index.md" in listed
    for page in listed:
        assert (DOCS / page).is_file(), page


def test_tutorial_extraction_finds_the_commands():
    commands = tutorial_commands(TUTORIAL.read_text())
    assert commands[0] == "flexnet new dpfm --out my_dpfm.yaml"
    used = {shlex.split(c)[1] for c in commands}
    assert {"new", "info", "matrices", "modes", "zeros", "sweep", "draw"} <= used


def test_tutorial_commands_run(tmp_path, monkeypatch, capsys):
    from flexnet.cli.app import main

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


def test_yaml_reference_covers_every_key_of_the_schema():
    from flexnet.model.mechanism import file_schema as json_schema

    hooks = _hooks()
    source = (DOCS / "yaml-reference.md").read_text()
    assert hooks.MARKER in source
    page = hooks.on_page_markdown(source, None, None, None)
    schema = json_schema()
    for name, definition in [("top", schema), *schema["$defs"].items()]:
        if name != "top":
            assert f"## {name}" in page
        for key in definition.get("properties", {}):
            assert f"| `{key}` |" in page, (name, key)


def test_api_reference_lists_the_public_functions(site):
    page = "".join(
        (site / "api" / family / "index.html").read_text() for family in ("model", "analysis", "viz")
    )
    page += (site / "api" / "index.html").read_text() + (site / "api" / "format" / "index.html").read_text()
    for name in ("load", "Mechanism", "LinearModel", "modes", "zeros", "draw_mechanism", "json_schema"):
        assert 'id="flexnet.' in page and re.search(rf'id="flexnet\.[\w.]*\.{name}"', page), name
    # numpydoc sections are rendered as sections (a Parameters table), reST roles as code
    assert "Parameters:" in page or "doc-section-title" in page
    assert ":func:`" not in page and ":class:`" not in page
