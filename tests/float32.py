"""The float32 copy of an experiment, for tests whose facts do not depend on the precision of
the updates (counts of rows, updates, files). The specs train in bfloat16 autocast, which a CPU
without AMX or AVX-512-BF16 emulates an order of magnitude slower than float32; in float32 such
a test takes the same time on any CPU."""

import contextlib
import dataclasses
from collections.abc import Iterator

import pytest

from memrl_core.experiments import EXPERIMENTS, get_experiment


@contextlib.contextmanager
def in_float32(name: str) -> Iterator[None]:
    """While inside, ``get_experiment(name)`` is the spec ``name`` with ``bf16`` left out of
    its agent settings (its runs are otherwise the same)."""
    spec = get_experiment(name)
    agent = tuple((k, v) for k, v in spec.agent if k != "bf16")
    with pytest.MonkeyPatch.context() as patch:
        patch.setitem(EXPERIMENTS, name, dataclasses.replace(spec, agent=agent))
        yield
