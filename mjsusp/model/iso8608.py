"""ISO 8608's road classes: the reference spatial frequency and each class's geometric mean of Gd(n0).

Plain numbers, no numpy: the road registry (:mod:`mjsusp.model.road_registry`) names the classes from them
without loading the road generators (:func:`mjsusp.model.road_profiles.iso_road` synthesises them).
"""

ISO_8608_N0 = 0.1  # cycles/m, reference spatial frequency

#: ISO 8608 classes: geometric mean of Gd(n0), m³ (16·4^k·1e-6 for A, B, …, H).
ISO_8608_GD: dict[str, float] = {c: 16e-6 * 4.0**k for k, c in enumerate("ABCDEFGH")}
