<?xml version="1.0" encoding="UTF-8"?>
<!--
  SROS2 access control for azimut_force_guide (policy format 0.2.0 of sros2).

  Who may move the robot: only the force guide publishes icr_command and only the bridge
  publishes joint_states and the safety topics (estop, robot_fault). Every other participant
  on the domain needs an enclave of this file, and the operator's enclave may only watch and
  call the services (enable, e-stop reset, parameters). Topic names are relative to the
  profile's ns="/": a namespace (the launch file's namespace:=...) goes into ns.

  Generating the keystore and the permissions (README, Security):
    ros2 security create_keystore ~/azimut_keystore
    for enclave in bringup can_bridge force_guide operator; do
      ros2 security create_enclave ~/azimut_keystore /azimut_force_guide/$enclave
    done
    ros2 security create_permission ~/azimut_keystore /azimut_force_guide/bringup \
      $(ros2 pkg prefix azimut_force_guide)/share/azimut_force_guide/config/sros2_policy.xml
    (the same for can_bridge, force_guide and operator)
    export ROS_SECURITY_KEYSTORE=~/azimut_keystore ROS_SECURITY_ENABLE=true
    export ROS_SECURITY_STRATEGY=Enforce
-->
<policy version="0.2.0">
  <enclaves>
    <!-- The robot: bringup, one process; the control loop does not cross DDS (no subscriptions). -->
    <enclave path="/azimut_force_guide/bringup">
      <profiles>
        <profile ns="/" node="can_bridge">
          <topics publish="ALLOW">
            <topic>joint_states</topic>
            <topic>odom</topic>
            <topic>handle_wrench</topic>
            <topic>estop</topic>
            <topic>robot_fault</topic>
            <topic>/diagnostics</topic>
            <topic>can_bridge/transition_event</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>can_bridge/estop</service>
            <service>can_bridge/reset_estop</service>
            <service>can_bridge/change_state</service>
            <service>can_bridge/get_available_states</service>
            <service>can_bridge/get_available_transitions</service>
            <service>can_bridge/get_state</service>
            <service>can_bridge/get_transition_graph</service>
            <service>can_bridge/describe_parameters</service>
            <service>can_bridge/get_parameter_types</service>
            <service>can_bridge/get_parameters</service>
            <service>can_bridge/get_type_description</service>
            <service>can_bridge/list_parameters</service>
            <service>can_bridge/set_parameters</service>
            <service>can_bridge/set_parameters_atomically</service>
          </services>
        </profile>
        <profile ns="/" node="force_guide">
          <topics publish="ALLOW">
            <topic>icr_command</topic>
            <topic>applied_wrench</topic>
            <topic>cmd_twist</topic>
            <topic>/diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>handle_contact</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>force_guide/enable</service>
            <service>force_guide/reset</service>
            <service>force_guide/describe_parameters</service>
            <service>force_guide/get_parameter_types</service>
            <service>force_guide/get_parameters</service>
            <service>force_guide/get_type_description</service>
            <service>force_guide/list_parameters</service>
            <service>force_guide/set_parameters</service>
            <service>force_guide/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <!-- Development, two processes: the bridge takes icr_command from the force guide only. -->
    <enclave path="/azimut_force_guide/can_bridge">
      <profiles>
        <profile ns="/" node="can_bridge">
          <topics publish="ALLOW">
            <topic>joint_states</topic>
            <topic>odom</topic>
            <topic>handle_wrench</topic>
            <topic>estop</topic>
            <topic>robot_fault</topic>
            <topic>/diagnostics</topic>
            <topic>can_bridge/transition_event</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>icr_command</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>can_bridge/estop</service>
            <service>can_bridge/reset_estop</service>
            <service>can_bridge/change_state</service>
            <service>can_bridge/get_available_states</service>
            <service>can_bridge/get_available_transitions</service>
            <service>can_bridge/get_state</service>
            <service>can_bridge/get_transition_graph</service>
            <service>can_bridge/describe_parameters</service>
            <service>can_bridge/get_parameter_types</service>
            <service>can_bridge/get_parameters</service>
            <service>can_bridge/get_type_description</service>
            <service>can_bridge/list_parameters</service>
            <service>can_bridge/set_parameters</service>
            <service>can_bridge/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <!-- Development, two processes: the force guide takes the samples and holds from the bridge only. -->
    <enclave path="/azimut_force_guide/force_guide">
      <profiles>
        <profile ns="/" node="force_guide">
          <topics publish="ALLOW">
            <topic>icr_command</topic>
            <topic>applied_wrench</topic>
            <topic>cmd_twist</topic>
            <topic>/diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>handle_contact</topic>
            <topic>joint_states</topic>
            <topic>estop</topic>
            <topic>robot_fault</topic>
            <topic>/clock</topic>
          </topics>
          <services reply="ALLOW">
            <service>force_guide/enable</service>
            <service>force_guide/reset</service>
            <service>force_guide/describe_parameters</service>
            <service>force_guide/get_parameter_types</service>
            <service>force_guide/get_parameters</service>
            <service>force_guide/get_type_description</service>
            <service>force_guide/list_parameters</service>
            <service>force_guide/set_parameters</service>
            <service>force_guide/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <!-- A person at the robot: ros2 param, ros2 service call, ros2 bag record, ros2 topic echo. -->
    <enclave path="/azimut_force_guide/operator">
      <profiles>
        <profile ns="/" node="operator">
          <topics publish="ALLOW">
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>*</topic>
            <topic>/clock</topic>
          </topics>
          <services request="ALLOW">
            <service>can_bridge/estop</service>
            <service>can_bridge/reset_estop</service>
            <service>can_bridge/change_state</service>
            <service>can_bridge/get_available_states</service>
            <service>can_bridge/get_available_transitions</service>
            <service>can_bridge/get_state</service>
            <service>can_bridge/get_transition_graph</service>
            <service>can_bridge/describe_parameters</service>
            <service>can_bridge/get_parameter_types</service>
            <service>can_bridge/get_parameters</service>
            <service>can_bridge/get_type_description</service>
            <service>can_bridge/list_parameters</service>
            <service>can_bridge/set_parameters</service>
            <service>can_bridge/set_parameters_atomically</service>
            <service>force_guide/enable</service>
            <service>force_guide/reset</service>
            <service>force_guide/describe_parameters</service>
            <service>force_guide/get_parameter_types</service>
            <service>force_guide/get_parameters</service>
            <service>force_guide/get_type_description</service>
            <service>force_guide/list_parameters</service>
            <service>force_guide/set_parameters</service>
            <service>force_guide/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
  </enclaves>
</policy>
