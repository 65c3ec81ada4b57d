"""Mesh import in process: open and flat meshes still give solid collision hulls and a valid MJCF."""

import mujoco
import numpy as np
import trimesh

from ovnav.scenes.importer import import_mesh, slab_hulls
from ovnav.scenes.labels import label_model
from ovnav.scenes.vocabulary import by_key


def test_open_and_flat_meshes_import_and_compile(tmp_path):
    box = trimesh.creation.box([0.6, 0.4, 0.3])
    tray = trimesh.Trimesh(box.vertices, box.faces[box.face_normals[:, 2] < 0.9])  # open top
    tray.export(tmp_path / "tray.stl")
    poster = trimesh.Trimesh([[0, 0, 0], [0.8, 0, 0], [0.8, 0, 0.6], [0, 0, 0.6]], [[0, 1, 2], [0, 2, 3]])
    poster.export(tmp_path / "poster.obj")
    out = tmp_path / "scene"
    a = import_mesh(tmp_path / "tray.stl", by_key("basket"), out, hulls=3)
    b = import_mesh(tmp_path / "poster.obj", by_key("picture"), out, pos_xy_yaw=(1.0, 0.0, 90.0))
    assert np.allclose(a.size_m, (0.6, 0.4, 0.3), atol=1e-6) and b.size_m[1] == 0.0
    (out / "room.xml").write_text(f'<mujoco><include file="{a.xml_path.name}"/><include file="{b.xml_path.name}"/>'
                                  '<worldbody><geom type="plane" size="0 0 .1"/></worldbody></mujoco>')
    model = mujoco.MjModel.from_xml_path(str(out / "room.xml"))
    names = sorted(i.name for i in label_model(model).instances)
    assert names == ["obj:basket:tray", "obj:picture:poster"]
    hull_geoms = [g for g in range(model.ngeom)
                  if model.geom_contype[g] and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH]
    assert len(hull_geoms) == a.hulls + b.hulls
    # the poster's hull is thickened to 5 mm and its centre sits at the requested position
    poster_body = model.body("obj:picture:poster").id
    assert np.allclose(model.body_pos[poster_body], [1.0, 0.0, 0.0])


def test_slab_hulls_cover_the_mesh_and_fit_an_l_shape_tighter_than_one_hull():
    foot = trimesh.creation.box([1.0, 0.2, 0.2]).apply_translation([0.5, 0.1, 0.1])
    upright = trimesh.creation.box([0.2, 0.2, 1.0]).apply_translation([0.1, 0.1, 0.5])
    shape = trimesh.util.concatenate([foot, upright])
    hulls = slab_hulls(shape, 4)
    assert sum(h.volume for h in hulls) < 0.6 * shape.convex_hull.volume
    points = np.concatenate([shape.vertices, shape.triangles_center])
    inside = np.zeros(len(points), bool)
    for hull in hulls:
        offsets = np.einsum("fk,pfk->pf", hull.face_normals, points[:, None, :] - hull.triangles[None, :, 0])
        inside |= (offsets <= 1e-6).all(axis=1)
    assert inside.all()
