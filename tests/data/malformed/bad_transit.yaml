grid: {width: 10, height: 10}
vehicles: [{start: [1, 1]}]
prior: {peaks: [{centre: [5, 5], height: 1}]}
targets: [{cell: [2, 2]}]
transit: {goals: [[1, 1], [2, 2]], lambdas: [1.5], popup: {centre: [3, 3]}}
