<?xml version="1.0"?>
<!--
  The Franka Emika Panda arm and hand for gf-evaluate's execution judge (evaluate/execution_judge.h).

  Kinematics: the published modified Denavit-Hartenberg table (Franka's "Robot and interface
  specifications", Craig's convention, no joint offsets), written as URDF joints: joint i's origin
  is (a, -sin(alpha) d, cos(alpha) d) with rpy (alpha, 0, 0) and it turns about its own z. Joint
  limits: the Panda's (not the FR3's). The flange is 0.107 m along link7's z; the hand is turned
  -pi/4 about it; the grasp frame of this project (ACRONYM / 6-DoF GraspNet: fingers close along
  x, approach z, origin at the hand base) is the hand frame turned -pi/2 about z.

  Collision: every arm link is a set of capsules (a cylinder with a sphere at each end, named
  capsule_*), sized to enclose the link's housing as seen on the robot (estimates, a few mm
  generous, not the vendor's meshes); the hand is its collision hull's bounding box and the two
  fingers are boxes at full opening (0.08 m), as the hand approaches a grasp open.
-->
<robot name="panda_judge">
  <link name="panda_link0">
    <collision name="capsule_base"><origin xyz="0 0 0.095"/><geometry><cylinder radius="0.08" length="0.09"/></geometry></collision>
    <collision name="capsule_base_end0"><origin xyz="0 0 0.05"/><geometry><sphere radius="0.08"/></geometry></collision>
    <collision name="capsule_base_end1"><origin xyz="0 0 0.14"/><geometry><sphere radius="0.08"/></geometry></collision>
  </link>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/><child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link1">
    <collision name="capsule_shoulder"><origin xyz="0 0 -0.095"/><geometry><cylinder radius="0.065" length="0.19"/></geometry></collision>
    <collision name="capsule_shoulder_end0"><origin xyz="0 0 -0.19"/><geometry><sphere radius="0.065"/></geometry></collision>
    <collision name="capsule_shoulder_end1"><origin xyz="0 0 0"/><geometry><sphere radius="0.065"/></geometry></collision>
  </link>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/><child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link2">
    <collision name="capsule_upper_arm"><origin xyz="0 -0.1 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.06" length="0.14"/></geometry></collision>
    <collision name="capsule_upper_arm_end0"><origin xyz="0 -0.03 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision name="capsule_upper_arm_end1"><origin xyz="0 -0.17 0"/><geometry><sphere radius="0.06"/></geometry></collision>
  </link>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/><child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link3">
    <collision name="capsule_upper_arm"><origin xyz="0 0 -0.09"/><geometry><cylinder radius="0.06" length="0.12"/></geometry></collision>
    <collision name="capsule_upper_arm_end0"><origin xyz="0 0 -0.15"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision name="capsule_upper_arm_end1"><origin xyz="0 0 -0.03"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision name="capsule_elbow_offset"><origin xyz="0.04125 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.06" length="0.0825"/></geometry></collision>
    <collision name="capsule_elbow_offset_end0"><origin xyz="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision name="capsule_elbow_offset_end1"><origin xyz="0.0825 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
  </link>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/><child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link4">
    <collision name="capsule_elbow"><origin xyz="0 0 0"/><geometry><cylinder radius="0.06" length="0.1"/></geometry></collision>
    <collision name="capsule_elbow_end0"><origin xyz="0 0 -0.05"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision name="capsule_elbow_end1"><origin xyz="0 0 0.05"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision name="capsule_forearm_offset"><origin xyz="-0.04125 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.06" length="0.0825"/></geometry></collision>
    <collision name="capsule_forearm_offset_end1"><origin xyz="-0.0825 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision name="capsule_forearm"><origin xyz="-0.0825 0.075 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.055" length="0.09"/></geometry></collision>
    <collision name="capsule_forearm_end1"><origin xyz="-0.0825 0.12 0"/><geometry><sphere radius="0.055"/></geometry></collision>
  </link>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/><child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link5">
    <collision name="capsule_forearm"><origin xyz="0 0 -0.13"/><geometry><cylinder radius="0.055" length="0.26"/></geometry></collision>
    <collision name="capsule_forearm_end0"><origin xyz="0 0 -0.26"/><geometry><sphere radius="0.055"/></geometry></collision>
    <collision name="capsule_forearm_end1"><origin xyz="0 0 0"/><geometry><sphere radius="0.055"/></geometry></collision>
  </link>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/><child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link6">
    <collision name="capsule_wrist"><origin xyz="0.044 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.05" length="0.088"/></geometry></collision>
    <collision name="capsule_wrist_end0"><origin xyz="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision name="capsule_wrist_end1"><origin xyz="0.088 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/><child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link7">
    <collision name="capsule_flange"><origin xyz="0 0 0.03"/><geometry><cylinder radius="0.045" length="0.06"/></geometry></collision>
    <collision name="capsule_flange_end0"><origin xyz="0 0 0"/><geometry><sphere radius="0.045"/></geometry></collision>
    <collision name="capsule_flange_end1"><origin xyz="0 0 0.06"/><geometry><sphere radius="0.045"/></geometry></collision>
  </link>
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/><child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <link name="panda_link8"/>
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/><child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/>
  </joint>
  <link name="panda_hand">
    <collision name="hand"><origin xyz="0 -0.0018 0.02005"/><geometry><box size="0.0632 0.2044 0.0919"/></geometry></collision>
    <collision name="finger_left"><origin xyz="0 0.0532 0.0853"/><geometry><box size="0.021 0.0264 0.0538"/></geometry></collision>
    <collision name="finger_right"><origin xyz="0 -0.0532 0.0853"/><geometry><box size="0.021 0.0264 0.0538"/></geometry></collision>
  </link>
  <joint name="grasp_joint" type="fixed">
    <parent link="panda_hand"/><child link="grasp"/>
    <origin xyz="0 0 0" rpy="0 0 -1.5707963267948966"/>
  </joint>
  <link name="grasp"/>
</robot>
