"""Experiments that join the simulator (``star_ris_uvaa``) and the learners (``sb3_hmcd``)."""
