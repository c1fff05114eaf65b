<?xml version="1.0" encoding="utf-8"?>
<!-- A textured PLY tetrahedron (texture coordinates in the PLY, an 8 x 8 random PNG) on a
     plastic floor under a 32 x 16 EXR environment with a bright patch: the Mitsuba XML path
     through PLY, bitmap, plastic and envmap, for ppmcl against Mitsuba 3's path tracer on one
     file (tools/mitsuba-xml-compare.sh). -->
<scene version="3.0.0">
  <default name="spp" value="64"/>
  <integrator type="path"><integer name="max_depth" value="6"/></integrator>
  <sensor type="perspective"><float name="fov" value="40"/>
    <transform name="to_world"><lookat origin="2, 1.5, 3" target="0.3, 0.3, 0.3" up="0, 1, 0"/></transform>
    <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
    <film type="hdrfilm"><integer name="width" value="320"/><integer name="height" value="240"/></film></sensor>
  <shape type="ply"><string name="filename" value="tetrahedron/tetrahedron.ply"/><boolean name="face_normals" value="true"/>
    <bsdf type="twosided"><bsdf type="diffuse"><texture type="bitmap" name="reflectance"><string name="filename" value="tetrahedron/texture.png"/></texture></bsdf></bsdf></shape>
  <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="3"/></transform>
    <bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.4"/></bsdf></shape>
  <emitter type="envmap"><string name="filename" value="tetrahedron/sky.exr"/><float name="scale" value="2"/></emitter>
</scene>
