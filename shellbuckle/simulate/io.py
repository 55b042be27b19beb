"""HDF5 output of a simulation (h5py): trajectory, spectrum with block errors, settings as attributes."""

from __future__ import annotations

import json

import numpy as np

from shellbuckle.simulate.run import block_error
from shellbuckle.simulate.spectrum import sphere_kernel


def spectrum_of(tr, proj, kT: float, R0: float = 1.0, burn_in: int = 0) -> dict:
    """<f_lm^2> (averaged over m) per l with block errors, and D(l) = kT/(R0^2 <f_lm^2>)."""
    f = tr.flm[burn_in:]
    f = f - f.mean(axis=0)
    ls, per = proj.per_l(f * f)
    mean, err = block_error(per, 16)
    D = kT / (R0**2 * mean)
    return {"l": ls, "flm2": mean, "flm2_err": err, "D": D, "D_err": D * err / mean}


def write_run(path, system, integrator, tr, proj, burn_in: int = 0, harmonic=None, settings=None,
              record=None) -> dict:
    """Write the run to HDF5; ``record``: the command's summary (flags, trusted) as the attribute "record"."""
    import h5py

    spec = spectrum_of(tr, proj, integrator.kT, system.R0, burn_in) if tr.flm is not None and len(tr.flm) > 2 else {}
    with h5py.File(path, "w") as h:
        h.attrs["settings"] = json.dumps(settings or {}, sort_keys=True, default=str)
        h.attrs["system"] = json.dumps(system.info, sort_keys=True, default=str)
        h.attrs["meta"] = json.dumps(tr.meta, sort_keys=True, default=str)
        h.attrs["stopped"] = tr.stopped
        if record is not None:
            from shellbuckle.formats import json_safe

            h.attrs["record"] = json.dumps(json_safe(record), sort_keys=True, allow_nan=False, default=str)
        h.attrs["kT"] = integrator.kT
        h.attrs["units"] = "lengths R0, energies Y R0^2, pressure Y/R0, time R0 sqrt(m/Y)"
        g = h.create_group("trajectory")
        for k in ("step", "time", "pressure", "enthalpy", "kinetic", "volume"):
            g.create_dataset(k, data=getattr(tr, k))
        if tr.flm is not None:
            g.create_dataset("flm", data=tr.flm, compression="gzip")
            g.create_dataset("modes_l", data=proj.l)
            g.create_dataset("modes_m", data=proj.m)
        if spec:
            s = h.create_group("spectrum")
            for k, v in spec.items():
                s.create_dataset(k, data=v)
            p = float(tr.pressure.mean()) if tr.pressure.size else 0.0
            s.create_dataset("D_sphere_kernel", data=sphere_kernel(spec["l"], system.kappa, system.Y, system.nu, p,
                                                                   system.R0))
            if harmonic is not None:
                _, hl = proj.per_l(np.asarray(harmonic))
                s.create_dataset("flm2_harmonic", data=hl)
                spec["D_over_harmonic_l2_to_l5"] = [float(x) for x in (hl / spec["flm2"])[:4]]
    return spec
