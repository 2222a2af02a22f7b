0

x:hsv20

