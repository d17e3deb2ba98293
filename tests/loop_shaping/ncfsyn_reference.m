% Independent reference for the loop_shaping tests and benchmark: Octave's ncfsyn (octave-control,
% SLICOT SB10ID) on the plugin's own plant and weights. Octave forms the shaped plant itself,
% Gs = W2 G W1, and balances it (prescale, SLICOT TB01ID) before ncfsyn: on the unbalanced series
% realisation (||A|| ~ 1e9 for a stage in SI units) SB10ID's Riccati residuals are ~1e-5 and gamma
% is off by 1e-4; balanced, its gamma agrees with the balanced care() to 1e-9.
%
%   octave-cli --no-gui --norc -q ncfsyn_reference.m <dir>
%
% reads <dir>/inputs.m, which defines
%   names    cell array of design names, e.g. {"classical", "multivariable"}
%   P        cell array of structs (a, b, c, d) of the plant, one per design (continuous)
%   W1, W2   cell arrays of structs (a, b, c, d), one per design
%   factor   the gamma factor (> 1)
%   freq_hz  the grid for the controller FRFs [Hz]
%   repeats  how many times to time each solve (0: no timing)
% and writes <dir>/outputs.txt, one value per line, per design in the order of `names`:
%   gamma_min      norm(N, inf) of the optimal (factor 1) loop, tolerance 1e-12
%   gamma_level    factor * gamma_min as SB10ID builds it: sqrt(1 + max eig(X Z)) factor
%   gamma_achieved norm(N, inf) of the loop with the factor controller
%   then for K = -(W1 Ks W2) (negative feedback, the plugin's convention) at every frequency the
%   entries (row-major) as "re im", then the same for Ks (positive feedback),
%   then the timing: median seconds of forming, balancing and synthesising (prescale, ncfsyn) and
%   of the two care() solves of the shaped plant's Riccati equations (0 when repeats is 0).
pkg load control
args = argv();
dir = args{1};
source(fullfile(dir, "inputs.m"));
out = fopen(fullfile(dir, "outputs.txt"), "w");
w = 2 * pi * freq_hz(:);
for i = 1:numel(names)
  G = ss(P{i}.a, P{i}.b, P{i}.c, P{i}.d);
  w1 = ss(W1{i}.a, W1{i}.b, W1{i}.c, W1{i}.d);
  w2 = ss(W2{i}.a, W2{i}.b, W2{i}.c, W2{i}.d);
  Gs = prescale(w2 * G * w1);
  [K1, N1] = ncfsyn(Gs, [], [], 1.0);
  [Ks, N] = ncfsyn(Gs, [], [], factor);
  K = w1 * Ks * w2;
  [a, b, c, d] = ssdata(Gs);
  R = eye(columns(b)) + d' * d;  S = eye(rows(c)) + d * d';
  Ar = a - b * (R \ (d' * c));
  X = care(Ar, b, c' * (S \ c), R);
  Z = care(Ar', c', b * (R \ b'), S);
  fprintf(out, "%.17g\n", norm(N1, inf, 1e-12));
  fprintf(out, "%.17g\n", factor * sqrt(1 + max(real(eig(X * Z)))));
  fprintf(out, "%.17g\n", norm(N, inf, 1e-12));
  H = freqresp(-K, w);
  for k = 1:numel(w)
    fprintf(out, "%.17g %.17g\n", [real(H(:, :, k)).'(:)'; imag(H(:, :, k)).'(:)']);
  end
  H = freqresp(Ks, w);
  for k = 1:numel(w)
    fprintf(out, "%.17g %.17g\n", [real(H(:, :, k)).'(:)'; imag(H(:, :, k)).'(:)']);
  end
  t_syn = zeros(max(repeats, 1), 1);  t_care = t_syn;
  for r = 1:repeats
    tic; ncfsyn(prescale(w2 * G * w1), [], [], factor); t_syn(r) = toc;
    tic; care(Ar, b, c' * (S \ c), R); care(Ar', c', b * (R \ b'), S); t_care(r) = toc;
  end
  fprintf(out, "%.17g\n%.17g\n", median(t_syn), median(t_care));
end
fclose(out);
