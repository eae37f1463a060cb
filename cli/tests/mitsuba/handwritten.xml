<?xml version="1.0" encoding="utf-8"?>
<!-- A scene written by hand for cli/tests/mitsuba.rs: what the exporter
     never writes (fov along x, a wide film, a rotated and scaled ground,
     a BSDF by reference, float reflectances, point emitters given by x,
     y and z), read by the demo and by Mitsuba alike. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <integrator type="direct"/>
    <sensor type="perspective">
        <float name="fov" value="70"/>
        <transform name="to_world">
            <lookat origin="4, -6, 5" target="0, 0, 0" up="0, 0, 1"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="40"/>
            <integer name="height" value="24"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <bsdf type="diffuse" id="grey">
        <float name="reflectance" value="0.6"/>
    </bsdf>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="60" y="50"/>
            <rotate z="1" angle="30"/>
            <translate x="1"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="0" z="0.7"/>
        <float name="radius" value="0.7"/>
        <ref id="grey"/>
    </shape>
    <shape type="sphere">
        <point name="center" value="1.5, 1, 0.4"/>
        <float name="radius" value="0.4"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.6, 0.6, 0.6"/>
        </bsdf>
    </shape>
    <emitter type="point">
        <point name="position" x="-1" y="-1" z="2.5"/>
        <rgb name="intensity" value="8, 6, 4"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="2, 0.5, 1.5"/>
        <rgb name="intensity" value="1, 3, 5"/>
    </emitter>
    <emitter type="point">
        <point name="position" value="0.5, 2.5, 3"/>
        <rgb name="intensity" value="10"/>
    </emitter>
</scene>
