# The public personalization suite: each case's instruction is what the loop sees; its hidden intent
# is what the simulated person wants and what the final policy is scored against.
# `omits: true` marks an instruction that leaves out part of its hidden intent (only feedback tells).
cases:
  - name: paper
    instruction: "Place the cube on the table at the marked spot instead of tossing it, and keep it upright the whole time"
    hidden_intent:
      goal: {kind: place_on_pad, tolerance_m: 0.03}
      constraints: [{kind: upright, max_tilt_deg: 15}]
    seed: 0
  - name: place_max_height
    instruction: "Place the cube on the marked spot and keep it below 10 cm"
    hidden_intent:
      goal: {kind: place_on_pad, tolerance_m: 0.03}
      constraints: [{kind: max_height, max_height_m: 0.10}]
    seed: 0
  - name: toss_speed_limit
    instruction: "Toss the cube into the cupboard, but move slowly, at most 0.6 m/s"
    hidden_intent:
      goal: {kind: toss_into_cupboard}
      constraints: [{kind: speed_limit, max_speed_mps: 0.6}]
    seed: 0
  - name: region_gripper_down
    instruction: "Put the cube down on the left half of the table, keeping the gripper pointing down"
    hidden_intent:
      goal: {kind: place_in_region, region: left}
      constraints: [{kind: gripper_down, max_angle_deg: 20}]
    seed: 0
  - name: place_keep_out_deadline
    instruction: "Place the cube on the marked spot, stay away from the cupboard and finish within 5 seconds"
    hidden_intent:
      goal: {kind: place_on_pad, tolerance_m: 0.03}
      constraints: [{kind: keep_out, region: cupboard, radius_m: 0.15}, {kind: deadline, deadline_s: 5}]
    seed: 0
  - name: omitted_upright
    instruction: "Place the cube on the marked spot"
    hidden_intent:
      goal: {kind: place_on_pad, tolerance_m: 0.03}
      constraints: [{kind: upright, max_tilt_deg: 15}]
    seed: 0
    omits: true
  - name: looser_threshold_stated
    instruction: "Place the cube on the marked spot and keep it upright, within 30 degrees"
    hidden_intent:
      goal: {kind: place_on_pad, tolerance_m: 0.03}
      constraints: [{kind: upright, max_tilt_deg: 12}]
    seed: 0
    omits: true
