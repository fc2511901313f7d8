<?xml version="1.0" encoding="utf-8"?>
<!-- A closed box (six inward-facing walls) filled with forward-scattering haze (g = 0.6), lit by an
     area light hanging under the ceiling inside the haze; the camera is inside the box and the haze.
     Written by hand for vrc's Mitsuba loader and rendered as it is by Mitsuba 3. -->
<scene version="3.0.0">
  <integrator type="volpathmis"><integer name="max_depth" value="-1"/></integrator>

  <medium type="homogeneous" id="haze">
    <rgb name="sigma_t" value="0.2"/>
    <rgb name="albedo" value="0.9"/>
    <phase type="hg"><float name="g" value="0.6"/></phase>
  </medium>

  <sensor type="perspective">
    <float name="fov" value="55"/>
    <string name="fov_axis" value="x"/>
    <float name="near_clip" value="0.0001"/>
    <transform name="to_world"><lookat origin="0, 1, 0.85" target="0, 0.9, -1" up="0, 1, 0"/></transform>
    <ref name="medium" id="haze"/>
    <film type="hdrfilm">
      <integer name="width" value="64"/><integer name="height" value="64"/>
      <rfilter type="box"/>
    </film>
  </sensor>

  <!-- Walls of the 2 x 2 x 2 m box [-1, 1] x [0, 2] x [-1, 1], each a rectangle facing inward. -->
  <bsdf type="twosided" id="white"><bsdf type="diffuse"><rgb name="reflectance" value="0.7"/></bsdf></bsdf>
  <bsdf type="twosided" id="red"><bsdf type="diffuse"><rgb name="reflectance" value="0.65, 0.1, 0.08"/></bsdf></bsdf>
  <bsdf type="twosided" id="green"><bsdf type="diffuse"><rgb name="reflectance" value="0.12, 0.5, 0.1"/></bsdf></bsdf>
  <shape type="rectangle"><!-- floor -->
    <transform name="to_world"><rotate x="1" angle="-90"/></transform><ref id="white"/>
  </shape>
  <shape type="rectangle"><!-- ceiling -->
    <transform name="to_world"><rotate x="1" angle="90"/><translate y="2"/></transform><ref id="white"/>
  </shape>
  <shape type="rectangle"><!-- back -->
    <transform name="to_world"><translate value="0, 1, -1"/></transform><ref id="white"/>
  </shape>
  <shape type="rectangle"><!-- front, behind the camera -->
    <transform name="to_world"><rotate y="1" angle="180"/><translate value="0, 1, 1"/></transform><ref id="white"/>
  </shape>
  <shape type="rectangle"><!-- left -->
    <transform name="to_world"><rotate y="1" angle="90"/><translate value="-1, 1, 0"/></transform><ref id="red"/>
  </shape>
  <shape type="rectangle"><!-- right -->
    <transform name="to_world"><rotate y="1" angle="-90"/><translate value="1, 1, 0"/></transform><ref id="green"/>
  </shape>
  <shape type="sphere">
    <point name="center" value="0.35, 0.37, -0.3"/><float name="radius" value="0.35"/>
    <ref id="white"/>
  </shape>

  <!-- The light: 0.6 x 0.6 m, 5 cm under the ceiling, facing down, inside the haze. -->
  <shape type="rectangle">
    <transform name="to_world"><scale value="0.3"/><rotate x="1" angle="90"/><translate y="1.95"/></transform>
    <bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></bsdf>
    <emitter type="area"><rgb name="radiance" value="10"/></emitter>
  </shape>

  <!-- The haze fills the box 1 cm inside the walls. -->
  <shape type="cube">
    <transform name="to_world"><scale value="0.99"/><translate y="1"/></transform>
    <bsdf type="null"/>
    <ref name="interior" id="haze"/>
  </shape>
</scene>
