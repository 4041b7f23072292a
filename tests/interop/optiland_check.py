"""Independent ray trace of the flat plano-convex lens with optiland (PyPI), for the optics cross-check.

Reads one JSON object from argv[1]: {"radius", "thickness", "index", "sheet_thickness", "fill_index",
"heights": [...]} (mm). Builds object at infinity -> sphere R (apex, convex to the object) -> silicone of
index `index` for `thickness` -> plane base -> `fill_index` medium for `sheet_thickness` -> image plane,
traces one real ray parallel to the axis per entrance height (in the meridional plane), and prints one
JSON object: {"optiland_version", "heights", "image_y"} with the real-ray height on the detector plane.
The script only measures; the Rust test compares.
"""

import json
import sys
import warnings

# optiland 0.6 warns about its own deprecated helpers and numba about internals; neither is ours.
warnings.filterwarnings("ignore")

import numpy as np
import optiland
from optiland import optic
from optiland.materials import IdealMaterial


def main() -> None:
    cfg = json.loads(sys.argv[1])
    r, t, n = cfg["radius"], cfg["thickness"], cfg["index"]
    s, nf = cfg["sheet_thickness"], cfg["fill_index"]
    heights = np.asarray(cfg["heights"], dtype=float)

    lens = optic.Optic()
    lens.surfaces.add(index=0, thickness=np.inf)
    lens.surfaces.add(index=1, thickness=t, radius=r, is_stop=True, material=IdealMaterial(n=n))
    base_material = "air" if nf == 1.0 else IdealMaterial(n=nf)
    lens.surfaces.add(index=2, thickness=s, radius=np.inf, material=base_material)
    lens.surfaces.add(index=3)
    # Entrance pupil diameter 2·h_max; each ray is traced at normalized pupil height Py = h / h_max.
    h_max = float(np.max(np.abs(heights)))
    lens.set_aperture(aperture_type="EPD", value=2.0 * h_max)
    lens.set_field_type(field_type="angle")
    lens.add_field(y=0.0)
    lens.add_wavelength(value=0.55, is_primary=True)

    py = heights / h_max
    rays = lens.trace_generic(Hx=0.0, Hy=0.0, Px=np.zeros_like(py), Py=py, wavelength=0.55)
    image_y = np.asarray(rays.y, dtype=float).ravel()
    print(json.dumps({
        "optiland_version": getattr(optiland, "__version__", "unknown"),
        "heights": heights.tolist(),
        "image_y": image_y.tolist(),
    }))


if __name__ == "__main__":
    main()
