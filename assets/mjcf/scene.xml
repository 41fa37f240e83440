<!--
  The truck on a road. The road is a static heightfield (hfield "road", geom "road"): it is what is rendered and
  the one source of road height that the tire law samples; it takes no part in contact (this model has none).
  The sizes here are placeholders: mjsusp.mjcf.build_spec sets the heightfield's grid, size and data from a Road,
  places it so that world x equals road x, and sets <statistic> and <map> for the field's length.

  A long, thin field makes MuJoCo's automatic extent huge (hundreds of metres), and the clipping planes are
  znear*extent and zfar*extent: renders would clip the truck away and show only sky. So the extent is the truck's
  size, znear small and zfar long enough to see down the road.
-->
<mujoco model="truck on a road">
  <include file="truck.xml"/>

  <option timestep="0.001" integrator="implicitfast">
    <flag energy="enable"/>
  </option>

  <statistic center="0.5 0 1.0" extent="10"/>

  <visual>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.55 0.55 0.55" specular="0.05 0.05 0.05"/>
    <rgba haze="0.55 0.65 0.75 1"/>
    <map znear="0.01" zfar="100" fogstart="20" fogend="60"/>
    <global azimuth="-60" elevation="-15" offwidth="1280" offheight="720"/>
    <quality shadowsize="4096"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.45 0.62 0.82" rgb2="0.05 0.08 0.15"
             width="512" height="3072"/>
    <texture name="asphalt" type="2d" builtin="flat" rgb1="0.24 0.24 0.25" mark="random" random="0.25"
             markrgb="0.42 0.42 0.42" width="512" height="512"/>
    <material name="asphalt" texture="asphalt" texrepeat="4 4" texuniform="true" reflectance="0"/>
    <texture name="grass" type="2d" builtin="checker" rgb1="0.2 0.36 0.16" rgb2="0.24 0.4 0.18" mark="random"
             random="0.05" markrgb="0.3 0.45 0.2" width="512" height="512"/>
    <material name="grass" texture="grass" texrepeat="20 20" texuniform="true" reflectance="0"/>
    <hfield name="road" nrow="2" ncol="2" size="50 2 0.001 0.2"/>
  </asset>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 100" dir="0.3 0.4 -1" diffuse="0.6 0.6 0.6"
           specular="0.1 0.1 0.1" castshadow="false"/>
    <geom name="road" type="hfield" hfield="road" pos="50 0 0" material="asphalt" contype="0" conaffinity="0"
          group="0"/>
    <geom name="ground" type="plane" pos="50 0 -0.05" size="150 60 1" material="grass" contype="0"
          conaffinity="0" group="0"/>
  </worldbody>
</mujoco>
