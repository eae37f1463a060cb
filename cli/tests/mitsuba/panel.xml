<?xml version="1.0" encoding="utf-8"?>
<!-- A scene written by hand for cli/tests/mitsuba.rs: open meshes, whose
     sides differ. An emitting square faces the camera and lights only the
     ground before it (Mitsuba's area emitter is one-sided); a wall beside
     it turns its front away from the panel and the camera, so that the
     camera sees its unlit back, black (Mitsuba's diffuse BSDF is
     one-sided too), and it shadows the ground behind it. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <integrator type="direct"/>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <transform name="to_world">
            <lookat origin="0.5, -5, 4" target="0.5, 0.5, 0.3" up="0, 0, 1"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="32"/>
            <integer name="height" value="32"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <bsdf type="diffuse" id="grey">
        <float name="reflectance" value="0.7"/>
    </bsdf>
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="50"/>
        </transform>
        <ref id="grey"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="panel.obj"/>
        <boolean name="face_normals" value="true"/>
        <bsdf type="diffuse">
            <float name="reflectance" value="0"/>
        </bsdf>
        <emitter type="area">
            <rgb name="radiance" value="4, 3, 2"/>
        </emitter>
    </shape>
    <shape type="obj">
        <string name="filename" value="wall.obj"/>
        <boolean name="face_normals" value="true"/>
        <ref id="grey"/>
    </shape>
</scene>
