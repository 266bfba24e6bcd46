<?xml version="1.0" encoding="UTF-8"?>
<!-- The role-allocation tree of the paper ("Decision-Making with Behaviour Trees").
     The operator's condition is checked once, before the robot acts: a robot action
     that is running keeps running when fatigue, weight or safety change. See
     role_allocation_reactive.xml for the recommended variant. -->
<root BTCPP_format="4" main_tree_to_execute="RoleAllocation">
  <BehaviorTree ID="RoleAllocation">
    <Fallback name="ROOT">
      <Sequence name="MainSequence">
        <GoHoming robot_command="{robot_command}" robot_feedback="{robot_feedback}" robot_pose="{robot_pose}" home_pose="{home_pose}" home_tolerance_m="{home_tolerance_m}"/>
        <CheckHumanSequenceCompleted human_sequence_completed="{human_sequence_completed}"/>
        <CheckBiomechanicsFatigue fatigue_level="{fatigue_level}" fatigue_threshold="{fatigue_threshold}"/>
        <CheckParcelWeight parcel_weight_kg="{parcel_weight_kg}" weight_limit_kg="{weight_limit_kg}"/>
        <Fallback name="ActionSequenceFallback">
          <Sequence name="NoWalkWithParcelSequence">
            <MoveToParcel robot_command="{robot_command}" robot_feedback="{robot_feedback}"/>
            <MoveArmToGrasp robot_command="{robot_command}" robot_feedback="{robot_feedback}"/>
            <CorrectGrip robot_command="{robot_command}" robot_feedback="{robot_feedback}"/>
            <GraspParcel robot_command="{robot_command}" robot_feedback="{robot_feedback}"/>
            <LiftParcel robot_command="{robot_command}" robot_feedback="{robot_feedback}"/>
            <MoveToContainer robot_command="{robot_command}" robot_feedback="{robot_feedback}"/>
            <ReleaseParcel robot_command="{robot_command}" robot_feedback="{robot_feedback}"/>
          </Sequence>
          <Sequence name="WalkWithParcelSequence">
            <ExecuteHumanActions robot_command="{robot_command}" robot_feedback="{robot_feedback}"/>
          </Sequence>
        </Fallback>
      </Sequence>
    </Fallback>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="GoHoming">
      <input_port name="robot_pose" type="std::vector&lt;double&gt;">x;y;z of the tool, metres, world frame</input_port>
      <input_port name="home_pose" type="std::vector&lt;double&gt;" default="0;0;0"/>
      <input_port name="home_tolerance_m" type="double" default="0.05"/>
      <output_port name="robot_command" type="std::string"/>
      <input_port name="robot_feedback" type="std::string"/>
    </Action>
    <Action ID="MoveToParcel">
      <output_port name="robot_command" type="std::string"/>
      <input_port name="robot_feedback" type="std::string"/>
    </Action>
    <Action ID="MoveArmToGrasp">
      <output_port name="robot_command" type="std::string"/>
      <input_port name="robot_feedback" type="std::string"/>
    </Action>
    <Action ID="CorrectGrip">
      <output_port name="robot_command" type="std::string"/>
      <input_port name="robot_feedback" type="std::string"/>
    </Action>
    <Action ID="GraspParcel">
      <output_port name="robot_command" type="std::string"/>
      <input_port name="robot_feedback" type="std::string"/>
    </Action>
    <Action ID="LiftParcel">
      <output_port name="robot_command" type="std::string"/>
      <input_port name="robot_feedback" type="std::string"/>
    </Action>
    <Action ID="MoveToContainer">
      <output_port name="robot_command" type="std::string"/>
      <input_port name="robot_feedback" type="std::string"/>
    </Action>
    <Action ID="ReleaseParcel">
      <output_port name="robot_command" type="std::string"/>
      <input_port name="robot_feedback" type="std::string"/>
    </Action>
    <Action ID="ExecuteHumanActions">
      <output_port name="robot_command" type="std::string"/>
      <input_port name="robot_feedback" type="std::string"/>
    </Action>
    <Condition ID="CheckHumanSequenceCompleted">
      <input_port name="human_sequence_completed" type="bool"/>
    </Condition>
    <Condition ID="CheckBiomechanicsFatigue">
      <input_port name="fatigue_level" type="double"/>
      <input_port name="fatigue_threshold" type="double" default="0.6"/>
    </Condition>
    <Condition ID="CheckParcelWeight">
      <input_port name="parcel_weight_kg" type="double"/>
      <input_port name="weight_limit_kg" type="double" default="16.0"/>
    </Condition>
    <Condition ID="CheckSafety">
      <input_port name="human_distance_m" type="double"/>
      <input_port name="safety_distance_m" type="double" default="0.5"/>
    </Condition>
  </TreeNodesModel>
</root>
