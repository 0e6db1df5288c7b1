grid: {width: 50, height: 50
