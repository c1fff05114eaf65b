<?xml version="1.0" encoding="utf-8"?>
<!-- Plastic under a mesh light: a red plastic ball on a grey plastic floor, lit only by a
     hexagonal emitting OBJ panel above them (scenes/mitsuba/lamp.obj), for ppmcl against
     Mitsuba 3's path tracer on one file (tools/mitsuba-xml-compare.sh). Plastic's coat
     mirrors the panel in the floor and the ball; everything else is diffuse. -->
<scene version="3.0.0">
    <default name="spp" value="256"/>

    <!-- Mitsuba's max_depth counts path segments, ppmcl's surface vertices: 6 is ppmcl's 5. -->
    <integrator type="path">
        <integer name="max_depth" value="6"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <string name="fov_axis" value="y"/>
        <transform name="to_world">
            <lookat origin="0, 1.6, 4" target="0, 0.6, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="320"/>
            <integer name="height" value="240"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle">
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <scale value="4"/>
        </transform>
        <bsdf type="plastic">
            <rgb name="diffuse_reflectance" value="0.5, 0.5, 0.5"/>
            <float name="int_ior" value="1.5"/>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" value="0, 0.6, 0"/>
        <float name="radius" value="0.6"/>
        <bsdf type="plastic">
            <rgb name="diffuse_reflectance" value="0.7, 0.15, 0.1"/>
            <float name="int_ior" value="1.5"/>
        </bsdf>
    </shape>

    <shape type="obj">
        <string name="filename" value="lamp.obj"/>
        <boolean name="face_normals" value="true"/>
        <emitter type="area">
            <rgb name="radiance" value="40"/>
        </emitter>
    </shape>
</scene>
