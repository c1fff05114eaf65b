<?xml version="1.0" encoding="utf-8"?>
<!-- scenes/cornell-box.json as a Mitsuba 3 scene: the measured Cornell box (millimetre OBJ
     files scaled to metres) lit by its ceiling light. -->
<scene version="3.0.0">
    <default name="spp" value="256"/>

    <!-- Mitsuba's max_depth counts path segments, ppmcl's surface vertices: 11 is ppmcl's 10. -->
    <integrator type="path">
        <integer name="max_depth" value="11"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="39.3077"/>
        <string name="fov_axis" value="x"/>
        <transform name="to_world">
            <lookat origin="0.278, 0.273, -0.8" target="0.278, 0.273, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="512"/>
            <integer name="height" value="512"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <bsdf type="twosided" id="white">
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.725, 0.71, 0.68"/>
        </bsdf>
    </bsdf>
    <bsdf type="twosided" id="red">
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.63, 0.065, 0.05"/>
        </bsdf>
    </bsdf>
    <bsdf type="twosided" id="green">
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.14, 0.45, 0.091"/>
        </bsdf>
    </bsdf>

    <shape type="obj">
        <string name="filename" value="../cornell-box/white.obj"/>
        <transform name="to_world"><scale value="0.001"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="../cornell-box/red.obj"/>
        <transform name="to_world"><scale value="0.001"/></transform>
        <ref id="red"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="../cornell-box/green.obj"/>
        <transform name="to_world"><scale value="0.001"/></transform>
        <ref id="green"/>
    </shape>

    <!-- The ceiling light, 0.13 x 0.105 m centred at (0.278, 0.5487, 0.2795), facing down
         (its local +z goes to -y); black, as the JSON's emitter without a material. -->
    <shape type="rectangle">
        <transform name="to_world">
            <matrix value="0 -0.065 0 0.278  0 0 -1 0.5487  0.0525 0 0 0.2795  0 0 0 1"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0"/>
        </bsdf>
        <emitter type="area">
            <rgb name="radiance" value="17, 12, 4"/>
        </emitter>
    </shape>
</scene>
