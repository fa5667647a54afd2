"""Access to the implementations under test (aerotether.reference and the Rust
aerotether._core), skipping cleanly where one is not built."""
from __future__ import annotations

import pytest

IMPLS = ("reference", "rust")


def available(name):
    try:
        if name == "reference":
            import aerotether.reference as ref

            return hasattr(ref, "System")
        if name == "rust":
            import aerotether._core as core

            return hasattr(core, "System")
    except Exception:  # noqa: BLE001 -- an import error means "not built"
        return False
    return False


def build(name, params):
    """System under test from a canonical dict, or skip if that implementation is absent."""
    if not available(name):
        pytest.skip(f"implementation '{name}' not available yet")
    if name == "reference":
        import aerotether.reference as ref

        return ref.System.from_dict(params)
    import aerotether

    if hasattr(aerotether, "System") and hasattr(aerotether.System, "from_dict"):
        return aerotether.System.from_dict(params)
    import aerotether._core as core

    return core.System(params)


def fast_system(params):
    """The fastest available implementation (Rust, else the reference), for integrations."""
    for name in ("rust", "reference"):
        if available(name):
            return name, build(name, params)
    pytest.skip("no implementation available yet")
