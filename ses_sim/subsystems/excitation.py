"""Wave excitation on the side hulls (Froude–Krylov and diffraction, from the BEM).

Taken at the wave frequency and applied at the encounter frequency, phase referenced
to x = 0 (``docs/model.md``, "Waves"). The wave table sums it like any other wave
term, so this subsystem has no kernel: its wave terms are its contributions.
"""

from __future__ import annotations

from ..subsystem import Channel, Contribution, Subsystem, WaveTerm


class Excitation(Subsystem):
    name = "excitation"

    def wave_terms(self):
        return (WaveTerm("f_excitation_heave", "excitation", dof=0), WaveTerm("f_excitation_pitch", "excitation", dof=1))

    def contributions(self):
        return (Contribution("f_excitation_heave", "force_heave"), Contribution("f_excitation_pitch", "force_pitch"))

    def channels(self):
        return (Channel("f_excitation_heave", "N", "wave excitation on the side hulls", "forces"),
                Channel("f_excitation_pitch", "N m", "wave excitation moment", "moments"))


def make(vessel) -> list[Subsystem]:
    return [Excitation(vessel)]
