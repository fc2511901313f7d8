<?xml version="1.0" encoding="utf-8"?>
<!-- Procedural smoke from a Mitsuba .vol grid (smoke32.vol: vrc-smoke --res 32, converted with
     vrc-smoke --to-vol) over a floor, lit by a point light and the sun. Written by hand for vrc's
     Mitsuba loader and rendered as it is by Mitsuba 3. -->
<scene version="3.0.0">
  <integrator type="volpath"><integer name="max_depth" value="-1"/></integrator>

  <sensor type="perspective">
    <float name="fov" value="45"/>
    <float name="near_clip" value="0.0001"/>
    <transform name="to_world"><lookat origin="0.3, 1.5, 3.6" target="0, 0.7, 0" up="0, 1, 0"/></transform>
    <film type="hdrfilm">
      <integer name="width" value="64"/><integer name="height" value="64"/>
      <rfilter type="box"/>
    </film>
  </sensor>

  <!-- The grid fills the unit cube mapped by its to_world: here [-1, 1] x [0.01, 2.01] x [-1, 1].
       The boundary cube is the same box. -->
  <shape type="cube">
    <transform name="to_world"><translate value="0, 1.01, 0"/></transform>
    <bsdf type="null"/>
    <medium type="heterogeneous" name="interior">
      <volume type="gridvolume" name="sigma_t">
        <string name="filename" value="smoke32.vol"/>
        <transform name="to_world"><scale value="2"/><translate value="-1, 0.01, -1"/></transform>
      </volume>
      <float name="scale" value="4"/>
      <rgb name="albedo" value="0.9"/>
      <phase type="hg"><float name="g" value="0.3"/></phase>
    </medium>
  </shape>

  <shape type="rectangle">
    <transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/></transform>
    <bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></bsdf>
  </shape>

  <emitter type="point">
    <point name="position" value="1.6, 2.4, 1.2"/>
    <rgb name="intensity" value="20"/>
  </emitter>
  <emitter type="directional">
    <vector name="direction" value="-0.4, -1, -0.3"/>
    <rgb name="irradiance" value="1.5, 1.4, 1.2"/>
  </emitter>
</scene>
