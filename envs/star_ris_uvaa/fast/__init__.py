"""The compiled (numba) fast path: kernels that mirror a numpy reference, and the layouts they share.

Every compiled function here has a documented numpy reference elsewhere in the package and a test that
holds the two together; ``ScenarioConfig.fast_path`` (default ``True``) picks the kernels, ``False`` the
references, for the whole slot at once:

- :mod:`.layout`       the constant vector, per-UAV result block and users' vector the kernels share
  (indices generated from one tuple of names each), and :class:`~.layout.FastSlot`, which packs a scenario
- :mod:`.slot`         one slot up to and after the STAR-RIS controller; reference: :mod:`star_ris_uvaa.physics`,
  :mod:`star_ris_uvaa.scenario`, :mod:`star_ris_uvaa.reward`
- :mod:`.uvaa`         the UVAA's links under either ``array_model`` and the normalising integral; reference:
  :mod:`star_ris_uvaa.physics.array`, :mod:`star_ris_uvaa.physics.nearfield`
- :mod:`.controllers`  the STAR-RIS controllers' kernels (ATSO's sweep, co-phasing); reference: their
  controller's ``configure`` in :mod:`star_ris_uvaa.ris_control`, which declares the kernel with ``kernel()``

:mod:`.controllers` imports nothing from :mod:`star_ris_uvaa.ris_control` (the kernels take plain arrays),
so that the controllers can import their kernels without an import cycle.
"""
