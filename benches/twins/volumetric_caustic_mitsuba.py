#!/usr/bin/env python3
"""Mitsuba 3 twin of ../shared/data/pbrt-v4/bitterli-volumetric-caustic/scene-v4.pbrt.

Validation only (never part of glint's build or tests): renders the same box of fog
(homogeneous, sigma_t 1, albedo 1, isotropic), glass sphere, interface front wall and tiny
light with Mitsuba's volpath, to check glint's media against an independent renderer.
Walls get the gas on both sides, as Mitsuba needs for surfaces inside a medium (pbrt-v4
keeps the ray's medium at surfaces without a MediumInterface). The image is mirrored in x
relative to pbrt's (handedness), which row-wise comparisons do not see.

Usage: ~/peers/bin/python volumetric_caustic_mitsuba.py SPP OUT.exr [RESOLUTION]
"""
import sys, os, numpy as np, mitsuba as mi
mi.set_variant('llvm_ad_rgb')
spp = int(sys.argv[1]); out = sys.argv[2]; res = int(sys.argv[3]) if len(sys.argv) > 3 else 256
import tempfile
PLY_DIR = tempfile.mkdtemp()
def ply(name, P):
    P = np.array(P, dtype=float).reshape(4, 3)
    f = os.path.join(PLY_DIR, f'{name}.ply')
    with open(f, 'w') as o:
        o.write('ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n')
        for p in P: o.write(f'{p[0]} {p[1]} {p[2]}\n')
        o.write('3 0 1 2\n3 0 2 3\n')
    return f
def diffuse(r): return {'type': 'twosided', 'material': {'type': 'diffuse', 'reflectance': {'type': 'rgb', 'value': r}}}
gas = {'type': 'homogeneous', 'albedo': 1.0, 'sigma_t': 1.0, 'phase': {'type': 'isotropic'}}
scene = {'type': 'scene',
  'integrator': {'type': 'volpath', 'max_depth': 8},
  'sensor': {'type': 'perspective', 'fov': 19.5, 'fov_axis': 'smaller',
     'to_world': mi.ScalarTransform4f().look_at(origin=[0,1,7], target=[0,1,6], up=[0,1,0]),
     'film': {'type': 'hdrfilm', 'width': res, 'height': res, 'rfilter': {'type': 'tent'}, 'component_format': 'float32'},
     'sampler': {'type': 'independent', 'sample_count': spp}},
  'gas': gas,
}
walls = {
 'floor': ([-1,0,-1, -1,0,1, 1,0,1, 1,0,-1], [0.725,0.71,0.68]),
 'ceiling': ([1,2,1, -1,2,1, -1,2,-1, 1,2,-1], [0.725,0.71,0.68]),
 'back': ([-1,0,-1, -1,2,-1, 1,2,-1, 1,0,-1], [0.725,0.71,0.68]),
 'right': ([1,0,-1, 1,2,-1, 1,2,1, 1,0,1], [0.14,0.45,0.091]),
 'left': ([-1,0,1, -1,2,1, -1,2,-1, -1,0,-1], [0.63,0.065,0.05]),
}
ref = {'type': 'ref', 'id': 'gas'}
for k, (P, r) in walls.items():
    scene[k] = {'type': 'ply', 'filename': ply(k, P), 'bsdf': diffuse(r), 'interior': ref, 'exterior': ref}
# Front wall: an interface, gas inside (normal +z points out of the box).
scene['front'] = {'type': 'ply', 'filename': ply('front', [-1,2,1, -1,0,1, 1,0,1, 1,2,1]), 'bsdf': {'type': 'null'}, 'interior': ref}
scene['sphere'] = {'type': 'sphere', 'center': [-0.22827, 1.2, 0.152505], 'radius': 0.3,
   'bsdf': {'type': 'dielectric', 'int_ior': 1.5, 'ext_ior': 1.0}, 'exterior': ref}
scene['light'] = {'type': 'ply', 'filename': ply('light', [-0.0025,1.98,-0.028, -0.0075,1.98,-0.028, -0.0075,1.98,-0.032, -0.0025,1.98,-0.032]),
   'bsdf': {'type': 'diffuse', 'reflectance': {'type': 'rgb', 'value': [0,0,0]}},
   'emitter': {'type': 'area', 'radiance': {'type': 'rgb', 'value': [541126.75, 381971.8, 127323.94]}},
   'interior': ref, 'exterior': ref}
s = mi.load_dict(scene)
img = mi.render(s)
mi.Bitmap(img).write(out)
print('wrote', out)
