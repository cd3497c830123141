"""The notebooks run clean, top to bottom, on tiny budgets (the quickstart's run feeds the analysis)."""

import os
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    run = tmp_path_factory.mktemp("nb") / "taxi"
    env = {"RRL_POP": "2", "RRL_GENERATIONS": "1", "RRL_FRAMES": "16384", "RRL_SEEDS": "1", "RRL_EPISODES": "4",
           "RRL_TOP_K": "2", "RRL_VALIDATION": "1", "RRL_RUN": str(run)}  # fmt: skip
    old = {k: os.environ.get(k) for k in env}
    os.environ.update(env)  # the kernel inherits the environment
    yield run
    for k, v in old.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def _execute(name: str) -> nbformat.NotebookNode:
    nb = nbformat.read(ROOT / "notebooks" / name, as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(ROOT)}}).execute()
    return nb


def _outputs(nb, kind):
    return [o for cell in nb.cells if cell.cell_type == "code" for o in cell.outputs if o.output_type == kind]


def test_quickstart_then_analysis(tiny):
    quick = _execute("quickstart.ipynb")
    assert not _outputs(quick, "error")
    text = "".join(o.get("text", "") for o in _outputs(quick, "stream"))
    assert "as evolved :" in text and "F_post" in text
    assert (tiny / "best_reward.json").is_file() and (tiny / "quickstart_curves.png").stat().st_size > 10_000
    images = [o for o in _outputs(quick, "execute_result") + _outputs(quick, "display_data") if "image/png" in o.data]
    assert images and any("text/latex" in o.data for o in _outputs(quick, "display_data"))
    analysis = _execute("analysis.ipynb")
    assert not _outputs(analysis, "error")
    assert (tiny / "fitness_per_generation.png").is_file() and (tiny / "analysis_tac.png").is_file()
    shown = [o for o in _outputs(analysis, "display_data") if "image/png" in o.data]
    assert len(shown) == 4  # fitness, sizes, TAC, learning curves
