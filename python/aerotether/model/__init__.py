"""The model: the parameter schema and its checks, the uniform-tether builder,
plausibility warnings, TOML in and out, the one state layout, and the
:class:`System` the Rust core builds from validated parameters."""
