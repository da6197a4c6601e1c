"""The grasp planner: gestures, templates refined in simulation, the knowledge base it
builds, the table planner and its motion executor, and the trigger servo."""
