grid: {width: 50, height: 50}
vehicles: []
prior: {peaks: []}
targets: []
