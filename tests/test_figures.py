"""The speed figures quoted by README.md and benchmarks/README.md are those of
benchmarks/results.json, as benchmarks/figures.py renders them (issue 30)."""

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def figures():
    spec = importlib.util.spec_from_file_location("bench_figures", ROOT / "benchmarks" / "figures.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_figure_a_row_names_is_in_results_json(figures):
    results = json.loads((ROOT / "benchmarks" / "results.json").read_text())
    missing = [f for t in figures.templates() for f in figures.fields(t)
               if f.split(".", 1)[1] not in results.get(f.split(".", 1)[0], {})]
    assert not missing, f"rows name figures results.json does not hold: {missing}"


def test_the_readmes_quote_results_json_as_rendered(figures):
    results = json.loads((ROOT / "benchmarks" / "results.json").read_text())
    for key, made in figures.blocks(results).items():
        for name, body in made.items():
            assert figures.current(figures.FILES[key], name) == body, (
                f"{figures.FILES[key].name}: block '{name}' is not what results.json gives; run python "
                "benchmarks/figures.py")


def test_a_missing_figure_is_caught(figures):
    results = json.loads((ROOT / "benchmarks" / "results.json").read_text())
    del results["peers"]["compiled_stride_ms"]
    with pytest.raises(KeyError):
        figures.blocks(results)
