"""The source documents' haptic mechanisms: URDF (generated from ``params/mechanisms.toml`` by
:mod:`hiro.mechanism_urdf`) + TOML sidecar with the loop closures (see :mod:`hiro.mechanism`)."""
