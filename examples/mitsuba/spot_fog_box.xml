<?xml version="1.0" encoding="utf-8"?>
<!-- A fog box lit by a spot light from above, on a floor: written by hand for vrc's Mitsuba loader
     (docs/scene-format.md) and rendered as it is by Mitsuba 3 (bench/vs-mitsuba). -->
<scene version="3.0.0">
  <default name="res" value="64"/>
  <integrator type="volpath"><integer name="max_depth" value="-1"/></integrator>

  <sensor type="perspective">
    <float name="fov" value="40"/>
    <float name="near_clip" value="0.0001"/>
    <transform name="to_world"><lookat origin="0, 1.6, 5.5" target="0, 0.9, 0" up="0, 1, 0"/></transform>
    <film type="hdrfilm">
      <integer name="width" value="$res"/><integer name="height" value="$res"/>
      <rfilter type="box"/>
    </film>
  </sensor>

  <medium type="homogeneous" id="fog">
    <rgb name="sigma_t" value="0.4, 0.5, 0.6"/>
    <rgb name="albedo" value="0.85"/>
    <phase type="isotropic"/>
  </medium>

  <!-- The fog: a 3 x 2 x 3 m box standing 1 cm above the floor. -->
  <shape type="cube">
    <transform name="to_world"><scale value="1.5, 1, 1.5"/><translate value="0, 1.01, 0"/></transform>
    <bsdf type="null"/>
    <ref name="interior" id="fog"/>
  </shape>

  <!-- The floor: a rectangle rotated from the xy plane to face up. -->
  <shape type="rectangle">
    <transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/></transform>
    <bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.6"/></bsdf></bsdf>
  </shape>

  <!-- A block in the fog. -->
  <shape type="cube">
    <transform name="to_world"><scale value="0.3"/><rotate y="1" angle="30"/><translate value="0.4, 0.31, 0.2"/></transform>
    <bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.5, 0.3"/></bsdf></bsdf>
  </shape>

  <emitter type="spot">
    <transform name="to_world"><lookat origin="-0.3, 2.8, 0.3" target="0, 0, 0" up="0, 0, 1"/></transform>
    <rgb name="intensity" value="60"/>
    <float name="cutoff_angle" value="25"/>
    <float name="beam_width" value="18"/>
  </emitter>
</scene>
