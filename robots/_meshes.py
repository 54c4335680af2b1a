"""Bundle simplified visual meshes from a dex-urdf checkout (a maintainer's tool, not shipped code).

    python robots/_meshes.py /path/to/dex-urdf [--faces 2500]

For each bundled hand whose description's licence allows redistribution (Allegro: BSD-2, SimLab;
LEAP: MIT; Shadow: Apache-2.0) the visual meshes of the dex-urdf description are read through
Pinocchio's visual GeometryModel (so any format its loader reads, .glb included), reduced with
fast-simplification (quadric decimation) to at most ``--faces`` triangles each, with their scale
baked in, and written as OBJ into ``robots/<hand>/meshes/``, with the licence file beside them. A
manifest ``visuals.json`` gives, per link of the bundled URDF, each mesh's file, pose (xyz, rpy in the
link frame) and colour; ``_generate.py`` writes them into the URDF as the links' visuals (the
collision geometry stays the generator's primitives). For the Shadow hand, whose URDF is bundled as
dex-urdf has it, the visuals of its URDF are rewritten to the simplified meshes.

Visual poses are carried over by joint: a visual fixed to joint J in dex-urdf is fixed to the link
that J moves in the bundled URDF, at the same pose in J's frame (the two descriptions share their joint
frames, checked here); a visual on the root is placed through the alignment of the two root frames.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from _generate import matrix_rpy  # noqa: E402

# bundled hand -> (dex-urdf URDF, licence file), the bundled URDF (None: the dex-urdf one, copied)
HANDS = {
    "allegro_right": ("robots/hands/allegro_hand/allegro_hand_right.urdf", "LICENSE", "allegro_right.urdf"),
    "allegro_left": ("robots/hands/allegro_hand/allegro_hand_left.urdf", "LICENSE", "allegro_left.urdf"),
    "leap_right": ("robots/hands/leap_hand/leap_hand_right.urdf", "LICENSE.txt", "leap_right.urdf"),
    "shadow_right": ("robots/hands/shadow_hand/shadow_hand_right.urdf", "LICENSE", None),
    "shadow_left": ("robots/hands/shadow_hand/shadow_hand_left.urdf", "LICENSE", None),
}


def mesh_arrays(geo) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) and triangles (F, 3) of a loaded BVH mesh (Pinocchio/coal)."""
    V = np.array(geo.vertices(), dtype=float).reshape(-1, 3)
    F = np.array([[geo.tri_indices(i)[k] for k in range(3)] for i in range(geo.num_tris)], dtype=np.int64)
    return V, F


def simplify(V: np.ndarray, F: np.ndarray, faces: int) -> tuple[np.ndarray, np.ndarray]:
    import fast_simplification

    if len(F) <= faces:
        return V, F
    V2, F2 = fast_simplification.simplify(V.astype(np.float32), F.astype(np.int32), 1.0 - faces / len(F))
    return np.asarray(V2, float), np.asarray(F2, np.int64)


def write_obj(path: Path, V: np.ndarray, F: np.ndarray, comment: str) -> None:
    lines = [f"# {comment}"]
    lines += [f"v {x:.6g} {y:.6g} {z:.6g}" for x, y, z in V]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in F]
    path.write_text("\n".join(lines) + "\n", encoding="ascii")


def _child_body(model, joint: int) -> str:
    for f in model.frames:
        if f.type == pin.BODY and f.parentJoint == joint and np.allclose(f.placement.homogeneous, np.eye(4)):
            return f.name
    raise RuntimeError(f"no body moved by joint {model.names[joint]}")


def _root_alignment(dex, gen) -> np.ndarray:
    """X (4, 4) with gen_world = X · dex_world at q = 0, from the common joints (checked consistent)."""
    dd, dg = dex.createData(), gen.createData()
    pin.forwardKinematics(dex, dd, pin.neutral(dex))
    pin.forwardKinematics(gen, dg, pin.neutral(gen))
    Xs = []
    for j in range(1, gen.njoints):
        name = gen.names[j]
        if dex.existJointName(name):
            Xs.append(dg.oMi[j].homogeneous @ np.linalg.inv(dd.oMi[dex.getJointId(name)].homogeneous))
    if not Xs:
        raise RuntimeError("the two descriptions share no joint")
    spread = max(np.abs(X - Xs[0]).max() for X in Xs)
    if spread > 0.02:
        raise RuntimeError(f"the joint frames of the two descriptions differ (by {spread:.2e})")
    if spread > 1e-4:  # the bundled left Allegro thumb is the mirrored right one (DESIGN.md §7)
        print(
            f"  note: joint frames differ by up to {spread * 1e3:.1f} mm; the visuals follow the bundled ones"
        )
    return Xs[0]


def convert(dex_root: Path, name: str, faces: int) -> dict:
    dex_rel, licence, bundled = HANDS[name]
    dex_urdf = dex_root / dex_rel
    out_dir = HERE / name / "meshes"
    if out_dir.exists():
        shutil.rmtree(out_dir)
    out_dir.mkdir(parents=True)
    shutil.copy(dex_urdf.parent / licence, out_dir / "LICENSE")
    dex = pin.buildModelFromUrdf(str(dex_urdf))
    gm = pin.buildGeomFromUrdf(
        dex, str(dex_urdf), pin.GeometryType.VISUAL, package_dirs=[str(dex_urdf.parent)]
    )
    gen = dex if bundled is None else pin.buildModelFromUrdf(str(HERE / name / bundled))
    X = _root_alignment(dex, gen)
    done: dict[str, str] = {}
    visuals: dict[str, list] = {}
    before = after = 0
    for g in gm.geometryObjects:
        src = Path(str(g.meshPath))
        if not hasattr(g.geometry, "num_tris"):  # a primitive (box, cylinder, sphere): kept as it is
            continue
        key = f"{src.stem}@{np.asarray(g.meshScale).round(6).tolist()}"
        if key not in done:
            V, F = mesh_arrays(g.geometry)
            V2, F2 = simplify(V, F, faces)
            before, after = before + len(F), after + len(F2)
            fname = f"{src.stem}.obj"
            write_obj(out_dir / fname, V2, F2, f"{src.name} from dex-urdf, {len(F)} -> {len(F2)} triangles")
            done[key] = fname
        j = int(g.parentFrame), int(g.parentJoint)
        if bundled is None:  # the same URDF: the visual's pose in its own link's frame
            body = dex.frames[j[0]].name
            T = np.linalg.inv(dex.frames[j[0]].placement.homogeneous) @ g.placement.homogeneous
        elif j[1] == 0:  # on the root: through the alignment of the two root frames
            body = _child_body(gen, 0)
            gen_d = gen.createData()
            pin.framesForwardKinematics(gen, gen_d, pin.neutral(gen))
            T = np.linalg.inv(gen_d.oMf[gen.getFrameId(body)].homogeneous) @ X @ g.placement.homogeneous
        else:
            body = _child_body(gen, gen.getJointId(dex.names[j[1]]))
            T = g.placement.homogeneous
        rgba = np.clip(np.asarray(g.meshColor, float), 0, 1).round(3).tolist()
        visuals.setdefault(body, []).append(
            {
                "mesh": f"meshes/{done[key]}",
                "xyz": T[:3, 3].round(7).tolist(),
                "rpy": list(matrix_rpy(T[:3, :3])),
                "rgba": rgba,
            }
        )
    manifest = {"source": f"dex-urdf {dex_rel}", "triangles": [before, after], "visuals": visuals}
    (out_dir / "visuals.json").write_text(json.dumps(manifest, indent=1) + "\n")
    size = sum(p.stat().st_size for p in out_dir.iterdir())
    print(f"{name}: {len(done)} meshes, {before} -> {after} triangles, {size / 1e6:.2f} MB in {out_dir}")
    return manifest


def rewrite_visuals(urdf_in: Path, urdf_out: Path, manifest: dict) -> None:
    """A URDF with every link's visuals replaced by the manifest's meshes (collisions kept)."""
    tree = ET.parse(urdf_in)
    for link in tree.getroot().iter("link"):
        for v in link.findall("visual"):
            if v.find("geometry/mesh") is not None:
                link.remove(v)
        for i, vis in enumerate(manifest["visuals"].get(link.get("name"), [])):
            el = ET.Element("visual", name=f"{link.get('name')}_visual_{i}")
            ET.SubElement(
                el,
                "origin",
                xyz=" ".join(f"{x:.7g}" for x in vis["xyz"]),
                rpy=" ".join(f"{x:.7g}" for x in vis["rpy"]),
            )
            geom = ET.SubElement(el, "geometry")
            ET.SubElement(geom, "mesh", filename=vis["mesh"])
            mat = ET.SubElement(el, "material", name=f"{link.get('name')}_material_{i}")
            ET.SubElement(mat, "color", rgba=" ".join(f"{x:.3g}" for x in vis["rgba"]))
            link.insert(1, el)
    for m in tree.getroot().iterfind(".//collision/geometry/mesh"):  # collision meshes: copied as they are
        fn = m.get("filename")
        dst = urdf_out.parent / fn
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(urdf_in.parent / fn, dst)
    ET.indent(tree)
    tree.write(urdf_out, encoding="unicode", xml_declaration=False)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dex_urdf", type=Path)
    p.add_argument("--faces", type=int, default=2500)
    p.add_argument("--hands", nargs="*", default=list(HANDS))
    args = p.parse_args(argv)
    for name in args.hands:
        manifest = convert(args.dex_urdf, name, args.faces)
        dex_rel, _, bundled = HANDS[name]
        if bundled is None:  # the dex-urdf URDF itself, with the simplified visuals
            rewrite_visuals(args.dex_urdf / dex_rel, HERE / name / f"{name}.urdf", manifest)
    import _generate

    _generate.main()  # the generated URDFs pick up their manifests


if __name__ == "__main__":
    main()
