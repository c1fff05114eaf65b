<?xml version="1.0" encoding="utf-8"?>
<!-- An image-textured floor: scenes/textures/tiles.png (tools/make-floor-texture.py), repeated
     3 x 3 times over the 8 m floor by the bitmap's to_uv, and a diffuse ball under a point
     light and a dim sky. Nothing specular, so Mitsuba 3's path tracer is an independent
     reference for ppmcl on one file (tools/mitsuba-xml-compare.sh): the bitmap's sRGB decoding,
     bilinear filtering, repeat, to_uv and the orientation of a rectangle's v. -->
<scene version="3.0.0">
    <default name="spp" value="256"/>

    <!-- Mitsuba's max_depth counts path segments, ppmcl's surface vertices: 6 is ppmcl's 5. -->
    <integrator type="path">
        <integer name="max_depth" value="6"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="45"/>
        <string name="fov_axis" value="y"/>
        <transform name="to_world">
            <lookat origin="0.5, 2.2, 4.5" target="0, 0.4, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="480"/>
            <integer name="height" value="360"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle">
        <!-- [-1,1]^2 facing +z, turned to face +y and scaled to 8 x 8 m -->
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <scale value="4"/>
        </transform>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <texture type="bitmap" name="reflectance">
                    <string name="filename" value="../textures/tiles.png"/>
                    <transform name="to_uv"><scale x="3" y="3"/></transform>
                </texture>
            </bsdf>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" value="-0.4, 0.6, -0.3"/>
        <float name="radius" value="0.6"/>
        <bsdf type="twosided">
            <bsdf type="diffuse"><rgb name="reflectance" value="0.7"/></bsdf>
        </bsdf>
    </shape>

    <emitter type="point">
        <point name="position" value="2, 4, 2"/>
        <rgb name="intensity" value="40"/>
    </emitter>
    <emitter type="constant">
        <rgb name="radiance" value="0.1"/>
    </emitter>
</scene>
