"""Pure physics kernels of the STAR-RIS-assisted UVAA system.

Every function is a pure function of numpy arrays (randomness only through an explicit
``rng: np.random.Generator``), with units and shapes stated in its docstring. One concept per module:

- :mod:`.constants`  physical constants and dB conversions
- :mod:`.geometry`   distances, unit vectors, pairwise separations
- :mod:`.array`      UVAA array factor, steering phases, normalising integral (eqs. 3, 11-12)
- :mod:`.nearfield`  the exact alternative to eq. 3: each UAV's own spherical wave (``array_model="exact"``)
- :mod:`.ris`        STAR-RIS UPA response and energy-splitting coefficients (eqs. 1-2, 5, 9)
- :mod:`.channels`   LoS / Rayleigh / Rician link models (eqs. 4, 6-8, 10)
- :mod:`.rate`       received signal, beamforming gains and sum rate (eqs. 11-13)
- :mod:`.energy`     rotary-wing propulsion power and slot energy (eqs. 14-15)
- :mod:`.mobility`   Gauss-Markov user mobility
"""
