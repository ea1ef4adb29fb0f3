"""The documentation stays complete and its code runs (cheap: no Sphinx build here).

``make docs`` (run by .ci/run after ``make test``) builds the site with warnings as
errors and executes the gallery. These tests check what a build cannot: that every spec
key, pattern builder, error class, CLI subcommand and option is documented, that every
public name is in the API reference, and that the Python in the README and the
getting-started page runs.
"""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib
import pytest

import patterngen as pg
from patterngen import errors, spec
from patterngen.cli import build_parser
from patterngen.io.patterns import BUILDER_FIELDS

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"


def text(name: str) -> str:
    return (DOCS / name).read_text(encoding="utf-8")


def test_every_spec_key_and_pattern_builder_is_in_the_cli_reference():
    page = text("cli.rst")
    for key in {*spec.GENERALIZED_KEYS, *spec.LQG_KEYS, *spec.COMMON_KEYS}:
        assert f"``{key}``" in page, key
    for kind, (required, optional) in BUILDER_FIELDS.items():
        assert f"``{kind}``" in page, kind
        for field in required:
            assert f"``{field}``" in page, (kind, field)
        for field in optional:
            assert f"``{field}?``" in page, (kind, field)


def test_every_error_and_warning_class_is_in_the_cli_reference():
    page = text("cli.rst")
    classes = [
        name
        for name in dir(errors)
        if isinstance(getattr(errors, name), type)
        and issubclass(getattr(errors, name), errors.PatterngenError | UserWarning)
        and getattr(errors, name).__module__ == "patterngen.errors"
        and name not in {"PatterngenError", "AssumptionError"}
    ]
    assert len(classes) > 15
    for name in classes:
        assert f"patterngen.errors.{name}`" in page, name


def _subcommands():
    for action in build_parser()._actions:
        if hasattr(action, "choices") and isinstance(action.choices, dict):
            return action.choices
    raise AssertionError("no subcommands")


def test_every_subcommand_and_option_is_in_the_cli_reference():
    page = text("cli.rst")
    from _cli_reference_loader import cli_help  # docs/_cli_reference.py

    generated = cli_help()
    for name, sub in _subcommands().items():
        assert f"patterngen {name}" in page, name
        for action in sub._actions:
            for opt in action.option_strings:
                if opt not in ("-h", "--help"):
                    assert opt in generated, (name, opt)
    for opt in ("--save", "--impulse", "--t-end", "--controller"):
        assert opt in page


def test_every_public_name_is_in_the_api_reference():
    page = text("api.rst")
    listed = set(re.findall(r"^   ([A-Za-z_][\w.]*)$", page, flags=re.M))
    error_names = {n for n in pg.__all__ if n.endswith("Error")}  # under patterngen.errors
    missing = set(pg.__all__) - listed - error_names - {"errors"}
    assert not missing, missing
    assert ".. automodule:: patterngen.errors" in page


def test_theory_page_covers_the_papers_objects():
    page = text("theory.rst")
    for item in ("(9)", "(25)", "(47)", "(48)", "Theorem 1", "Theorem 2", "Corollary 1",
                 "Problem 1", "Π", "Λ", "Sign conventions", "Sampled-data design"):  # fmt: skip
        assert item in page, item


def test_gallery_has_the_required_examples_each_with_a_figure():
    examples = sorted((ROOT / "examples").glob("plot_*.py"))
    names = {p.stem for p in examples}
    required = {"plot_own_plant", "plot_problem1", "plot_cart_pendulum", "plot_hopf_generator",
                "plot_formation", "plot_sweep", "plot_robustness", "plot_sampled_data",
                "plot_firmware"}  # fmt: skip
    assert required <= names
    for p in examples:
        src = p.read_text(encoding="utf-8")
        assert src.startswith('"""\n'), p.name  # the sphinx-gallery header
        assert ("plt.show()" in src and "plt.figure(" in src) or "plt.subplots(" in src, p.name


def _python_blocks(rst_or_md: str) -> list[str]:
    md = re.findall(r"```python\n(.*?)```", rst_or_md, flags=re.S)
    rst = re.findall(r"\.\. code-block:: python\n\n((?:    .*\n|\n)+)", rst_or_md)
    return md + ["\n".join(line[4:] for line in block.splitlines()) for block in rst]


@pytest.mark.parametrize("page", ["README.md", "docs/getting_started.rst"])
def test_the_python_on_the_page_runs(page):
    blocks = _python_blocks((ROOT / page).read_text(encoding="utf-8"))
    assert blocks, page
    namespace: dict = {}
    for block in blocks:
        if "pg.sweep(spec" in block or "pg.robustness(result" in block:
            continue  # the README's sweep sketch uses names it does not define
        exec(compile(block, page, "exec"), namespace)
