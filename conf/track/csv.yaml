# Any closed-loop CSV: racing line (# x_m,y_m) or centre line (# x_m,y_m,w_tr_right_m,w_tr_left_m), detected from
# the header. Usage: track=csv track.path=/abs/path/to/file.csv
kind: csv
name: csv
path: ???
smoothing_m: 0.3
closed: true
