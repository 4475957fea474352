"""The README's Python example runs as written."""

from __future__ import annotations

import re

import pytest

from tests.conftest import REPOSITORY


def test_readme_python_example_runs():
    text = (REPOSITORY / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.DOTALL)
    assert blocks, "README has a Python example"
    namespace: dict[str, object] = {}
    exec(compile(blocks[0], "README.md", "exec"), namespace)  # the project's own example
    gains = namespace["gains"]
    # ωn = 20 rad/s, ζ = 0.7: k1 = 2ζωn = 28 1/s, k2 = ωn² = 400 1/s² (closed form).
    assert gains.k1 == pytest.approx((28.0, 28.0, 28.0), rel=1e-14)
    assert gains.k2 == pytest.approx((400.0, 400.0, 400.0), rel=1e-14)
    assert namespace["analysis"].axes[0].k2 == pytest.approx(400.0, rel=0.0)


def test_readme_quick_start_is_two_commands():
    text = (REPOSITORY / "README.md").read_text(encoding="utf-8")
    quick_start = text.split("## Quick start", 1)[1].split("##", 1)[0]
    block = re.search(r"```sh\n(.*?)```", quick_start, flags=re.DOTALL).group(1)
    assert block.split("\n")[:-1] == ["make report", "make test"]
