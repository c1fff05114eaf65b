<?xml version="1.0" encoding="utf-8"?>
<!-- scenes/sphere.json as a Mitsuba 3 scene: a green glass sphere on a floor under a point
     light. `ppmcl render` reads it as it is; Mitsuba 3 renders it (ptracer for the caustic). -->
<scene version="3.0.0">
    <default name="spp" value="256"/>

    <!-- Mitsuba's max_depth counts path segments, ppmcl's surface vertices: 11 is ppmcl's 10. -->
    <integrator type="ptracer">
        <integer name="max_depth" value="11"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <string name="fov_axis" value="y"/>
        <transform name="to_world">
            <lookat origin="0, 2.2, 6.5" target="0, 0.8, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
            <integer name="seed" value="1"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="640"/>
            <integer name="height" value="480"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <!-- Mitsuba's diffuse is black from behind unless twosided; ppmcl's reflects on both sides. -->
    <bsdf type="twosided" id="floor">
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.75, 0.75, 0.75"/>
        </bsdf>
    </bsdf>
    <!-- ppmcl's ior is int_ior / ext_ior: 1.5 in vacuum; its tint is the transmittance. -->
    <bsdf type="dielectric" id="green">
        <float name="int_ior" value="1.5"/>
        <float name="ext_ior" value="1"/>
        <rgb name="specular_transmittance" value="0.55, 0.9, 0.55"/>
    </bsdf>

    <shape type="sphere">
        <point name="center" x="0" y="1" z="0"/>
        <float name="radius" value="1"/>
        <ref id="green"/>
    </shape>

    <!-- Mitsuba's rectangle is [-1,1]^2 at z = 0 facing +z: this matrix makes it the JSON's
         floor quad, corner (-8,0,-8), edge1 (0,0,16), edge2 (16,0,0), facing +y. -->
    <shape type="rectangle">
        <transform name="to_world">
            <matrix value="0 8 0 0  0 0 1 0  8 0 0 0  0 0 0 1"/>
        </transform>
        <ref id="floor"/>
    </shape>

    <emitter type="point">
        <point name="position" x="4" y="6" z="3"/>
        <rgb name="intensity" value="100"/>
    </emitter>
</scene>
