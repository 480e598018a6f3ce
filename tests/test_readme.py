"""Every Python example in the README runs, and the printed quick-start table is what the code prints."""

import contextlib
import io
import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_python_block_runs(index, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(BLOCKS[index], f"README block {index}", "exec"), {"__name__": "__readme__"})


def test_quickstart_table_is_what_the_code_prints():
    import planetmodes as pm

    shown = re.search(r"prints\n\n```text\n(.*?)```", README.read_text(), flags=re.S).group(1).rstrip()
    table = pm.examples.eritenel_parker_2009(planets=4).modes().table(count=10)
    assert table == shown


def test_readme_has_the_blocks():
    assert len(BLOCKS) >= 8
