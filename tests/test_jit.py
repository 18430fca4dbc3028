"""The compiled kernels' cache is invalidated by a change to any compiled source."""

import hashlib
import re
from pathlib import Path

import prolong
from prolong import _jit
from prolong.control import _gi, _kernel, _rules
from prolong.simulation import _fast

ROOT = Path(prolong.__file__).parent


def test_every_module_that_compiles_is_in_the_digest():
    """A module that imports prolong._jit and is missing from SOURCES would keep stale
    kernels of its callees (numba stamps only the defining file)."""
    users = {
        p.relative_to(ROOT).as_posix()
        for p in ROOT.rglob("*.py")
        if re.search(r"^from prolong\._jit import", p.read_text(encoding="utf-8"), re.M)
    }
    assert users | {"_validation.py"} == set(_jit.SOURCES)  # + the constants they read


def test_a_cached_kernel_is_stamped_with_the_digest_of_all_compiled_sources():
    for kernel in (_kernel.guard_step, _kernel.mpc_step, _fast.run_guarded, _gi.gi_solve,
                   _rules.project):  # fmt: skip
        stamp = kernel._cache._cache_file._source_stamp
        assert stamp[1] == _jit._DIGEST
    h = hashlib.sha256()  # the digest of the files as they are now
    for name in _jit.SOURCES:
        h.update((ROOT / name).read_bytes())
    assert _jit._DIGEST == h.hexdigest()
