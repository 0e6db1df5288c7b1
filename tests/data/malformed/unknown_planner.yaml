grid: {width: 10, height: 10}
vehicles: [{start: [1, 1]}]
prior: {peaks: [{centre: [5, 5], height: 1}]}
targets: [{cell: [2, 2]}]
planner: nosuch
planner_options: {colour: red}
