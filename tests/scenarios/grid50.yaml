# 50 robots in one world on a 10 x 5 grid of cells 3 m apart: robot i's cell is centred on
# (3 (i % 10) - 13.5, 3 (i // 10) - 6) m, and it follows a 1 m circle around it from the start angle
# 2 pi i / 50, starting 0.2 m outside the circle. Neighbouring circles are 1 m apart.
name: grid50
seed: 3
duration: 1.5
robots:
  - {name: r00, initial_pose: {x: -12.3000, y: -6.0000, theta: 1.5708}, path: {type: circle, radius: 1.0, period: 20, origin: [-13.5, -6.0], start_angle: 0.0}}
  - {name: r01, initial_pose: {x: -9.3095, y: -5.8496, theta: 1.6965}, path: {type: circle, radius: 1.0, period: 20, origin: [-10.5, -6.0], start_angle: 0.1257}}
  - {name: r02, initial_pose: {x: -6.3377, y: -5.7016, theta: 1.8221}, path: {type: circle, radius: 1.0, period: 20, origin: [-7.5, -6.0], start_angle: 0.2513}}
  - {name: r03, initial_pose: {x: -3.3843, y: -5.5582, theta: 1.9478}, path: {type: circle, radius: 1.0, period: 20, origin: [-4.5, -6.0], start_angle: 0.377}}
  - {name: r04, initial_pose: {x: -0.4485, y: -5.4218, theta: 2.0735}, path: {type: circle, radius: 1.0, period: 20, origin: [-1.5, -6.0], start_angle: 0.5027}}
  - {name: r05, initial_pose: {x: 2.4708, y: -5.2947, theta: 2.1991}, path: {type: circle, radius: 1.0, period: 20, origin: [1.5, -6.0], start_angle: 0.6283}}
  - {name: r06, initial_pose: {x: 5.3747, y: -5.1785, theta: 2.3248}, path: {type: circle, radius: 1.0, period: 20, origin: [4.5, -6.0], start_angle: 0.754}}
  - {name: r07, initial_pose: {x: 8.2650, y: -5.0754, theta: 2.4504}, path: {type: circle, radius: 1.0, period: 20, origin: [7.5, -6.0], start_angle: 0.8796}}
  - {name: r08, initial_pose: {x: 11.1430, y: -4.9868, theta: 2.5761}, path: {type: circle, radius: 1.0, period: 20, origin: [10.5, -6.0], start_angle: 1.0053}}
  - {name: r09, initial_pose: {x: 14.0109, y: -4.9142, theta: 2.7018}, path: {type: circle, radius: 1.0, period: 20, origin: [13.5, -6.0], start_angle: 1.131}}
  - {name: r10, initial_pose: {x: -13.1291, y: -1.8587, theta: 2.8274}, path: {type: circle, radius: 1.0, period: 20, origin: [-13.5, -3.0], start_angle: 1.2566}}
  - {name: r11, initial_pose: {x: -10.2751, y: -1.8213, theta: 2.9531}, path: {type: circle, radius: 1.0, period: 20, origin: [-10.5, -3.0], start_angle: 1.3823}}
  - {name: r12, initial_pose: {x: -7.4247, y: -1.8024, theta: 3.0788}, path: {type: circle, radius: 1.0, period: 20, origin: [-7.5, -3.0], start_angle: 1.508}}
  - {name: r13, initial_pose: {x: -4.5753, y: -1.8024, theta: 3.2044}, path: {type: circle, radius: 1.0, period: 20, origin: [-4.5, -3.0], start_angle: 1.6336}}
  - {name: r14, initial_pose: {x: -1.7249, y: -1.8213, theta: 3.3301}, path: {type: circle, radius: 1.0, period: 20, origin: [-1.5, -3.0], start_angle: 1.7593}}
  - {name: r15, initial_pose: {x: 1.1291, y: -1.8587, theta: 3.4558}, path: {type: circle, radius: 1.0, period: 20, origin: [1.5, -3.0], start_angle: 1.885}}
  - {name: r16, initial_pose: {x: 3.9891, y: -1.9142, theta: 3.5814}, path: {type: circle, radius: 1.0, period: 20, origin: [4.5, -3.0], start_angle: 2.0106}}
  - {name: r17, initial_pose: {x: 6.8570, y: -1.9868, theta: 3.7071}, path: {type: circle, radius: 1.0, period: 20, origin: [7.5, -3.0], start_angle: 2.1363}}
  - {name: r18, initial_pose: {x: 9.7351, y: -2.0753, theta: 3.8327}, path: {type: circle, radius: 1.0, period: 20, origin: [10.5, -3.0], start_angle: 2.2619}}
  - {name: r19, initial_pose: {x: 12.6252, y: -2.1785, theta: 3.9584}, path: {type: circle, radius: 1.0, period: 20, origin: [13.5, -3.0], start_angle: 2.3876}}
  - {name: r20, initial_pose: {x: -14.4708, y: 0.7053, theta: 4.0841}, path: {type: circle, radius: 1.0, period: 20, origin: [-13.5, 0.0], start_angle: 2.5133}}
  - {name: r21, initial_pose: {x: -11.5515, y: 0.5781, theta: 4.2097}, path: {type: circle, radius: 1.0, period: 20, origin: [-10.5, 0.0], start_angle: 2.6389}}
  - {name: r22, initial_pose: {x: -8.6157, y: 0.4418, theta: 4.3354}, path: {type: circle, radius: 1.0, period: 20, origin: [-7.5, 0.0], start_angle: 2.7646}}
  - {name: r23, initial_pose: {x: -5.6623, y: 0.2984, theta: 4.4611}, path: {type: circle, radius: 1.0, period: 20, origin: [-4.5, 0.0], start_angle: 2.8903}}
  - {name: r24, initial_pose: {x: -2.6905, y: 0.1504, theta: 4.5867}, path: {type: circle, radius: 1.0, period: 20, origin: [-1.5, 0.0], start_angle: 3.0159}}
  - {name: r25, initial_pose: {x: 0.3000, y: -0.0000, theta: 4.7124}, path: {type: circle, radius: 1.0, period: 20, origin: [1.5, 0.0], start_angle: 3.1416}}
  - {name: r26, initial_pose: {x: 3.3095, y: -0.1505, theta: 4.8381}, path: {type: circle, radius: 1.0, period: 20, origin: [4.5, 0.0], start_angle: 3.2673}}
  - {name: r27, initial_pose: {x: 6.3377, y: -0.2984, theta: 4.9637}, path: {type: circle, radius: 1.0, period: 20, origin: [7.5, 0.0], start_angle: 3.3929}}
  - {name: r28, initial_pose: {x: 9.3843, y: -0.4418, theta: 5.0894}, path: {type: circle, radius: 1.0, period: 20, origin: [10.5, 0.0], start_angle: 3.5186}}
  - {name: r29, initial_pose: {x: 12.4484, y: -0.5781, theta: 5.2150}, path: {type: circle, radius: 1.0, period: 20, origin: [13.5, 0.0], start_angle: 3.6442}}
  - {name: r30, initial_pose: {x: -14.4708, y: 2.2947, theta: 5.3407}, path: {type: circle, radius: 1.0, period: 20, origin: [-13.5, 3.0], start_angle: 3.7699}}
  - {name: r31, initial_pose: {x: -11.3747, y: 2.1785, theta: 5.4664}, path: {type: circle, radius: 1.0, period: 20, origin: [-10.5, 3.0], start_angle: 3.8956}}
  - {name: r32, initial_pose: {x: -8.2649, y: 2.0754, theta: 5.5920}, path: {type: circle, radius: 1.0, period: 20, origin: [-7.5, 3.0], start_angle: 4.0212}}
  - {name: r33, initial_pose: {x: -5.1430, y: 1.9868, theta: 5.7177}, path: {type: circle, radius: 1.0, period: 20, origin: [-4.5, 3.0], start_angle: 4.1469}}
  - {name: r34, initial_pose: {x: -2.0109, y: 1.9142, theta: 5.8434}, path: {type: circle, radius: 1.0, period: 20, origin: [-1.5, 3.0], start_angle: 4.2726}}
  - {name: r35, initial_pose: {x: 1.1291, y: 1.8587, theta: 5.9690}, path: {type: circle, radius: 1.0, period: 20, origin: [1.5, 3.0], start_angle: 4.3982}}
  - {name: r36, initial_pose: {x: 4.2752, y: 1.8213, theta: 6.0947}, path: {type: circle, radius: 1.0, period: 20, origin: [4.5, 3.0], start_angle: 4.5239}}
  - {name: r37, initial_pose: {x: 7.4247, y: 1.8024, theta: 6.2204}, path: {type: circle, radius: 1.0, period: 20, origin: [7.5, 3.0], start_angle: 4.6496}}
  - {name: r38, initial_pose: {x: 10.5753, y: 1.8024, theta: 6.3460}, path: {type: circle, radius: 1.0, period: 20, origin: [10.5, 3.0], start_angle: 4.7752}}
  - {name: r39, initial_pose: {x: 13.7249, y: 1.8213, theta: 6.4717}, path: {type: circle, radius: 1.0, period: 20, origin: [13.5, 3.0], start_angle: 4.9009}}
  - {name: r40, initial_pose: {x: -13.1292, y: 4.8587, theta: 6.5973}, path: {type: circle, radius: 1.0, period: 20, origin: [-13.5, 6.0], start_angle: 5.0265}}
  - {name: r41, initial_pose: {x: -9.9891, y: 4.9142, theta: 6.7230}, path: {type: circle, radius: 1.0, period: 20, origin: [-10.5, 6.0], start_angle: 5.1522}}
  - {name: r42, initial_pose: {x: -6.8570, y: 4.9868, theta: 6.8487}, path: {type: circle, radius: 1.0, period: 20, origin: [-7.5, 6.0], start_angle: 5.2779}}
  - {name: r43, initial_pose: {x: -3.7351, y: 5.0754, theta: 6.9743}, path: {type: circle, radius: 1.0, period: 20, origin: [-4.5, 6.0], start_angle: 5.4035}}
  - {name: r44, initial_pose: {x: -0.6252, y: 5.1785, theta: 7.1000}, path: {type: circle, radius: 1.0, period: 20, origin: [-1.5, 6.0], start_angle: 5.5292}}
  - {name: r45, initial_pose: {x: 2.4708, y: 5.2947, theta: 7.2257}, path: {type: circle, radius: 1.0, period: 20, origin: [1.5, 6.0], start_angle: 5.6549}}
  - {name: r46, initial_pose: {x: 5.5516, y: 5.4219, theta: 7.3513}, path: {type: circle, radius: 1.0, period: 20, origin: [4.5, 6.0], start_angle: 5.7805}}
  - {name: r47, initial_pose: {x: 8.6157, y: 5.5583, theta: 7.4770}, path: {type: circle, radius: 1.0, period: 20, origin: [7.5, 6.0], start_angle: 5.9062}}
  - {name: r48, initial_pose: {x: 11.6623, y: 5.7016, theta: 7.6027}, path: {type: circle, radius: 1.0, period: 20, origin: [10.5, 6.0], start_angle: 6.0319}}
  - {name: r49, initial_pose: {x: 14.6905, y: 5.8496, theta: 7.7283}, path: {type: circle, radius: 1.0, period: 20, origin: [13.5, 6.0], start_angle: 6.1575}}
