namespace ClumsyCore;

/// <summary>
/// A NURBS curve (non-uniform rational B-spline) of degree 1–3, as a VDA 5050 edge trajectory
/// describes one: evaluated with de Boor's algorithm in homogeneous coordinates (L. Piegl, W. Tiller,
/// <i>The NURBS Book</i>, 2nd ed., algorithms A2.1 and A4.1), and parametrised by arc length once,
/// when it is made.
/// </summary>
internal sealed class NurbsSegment : PathSegment
{
    /// <summary>Parameter steps used to measure the curve (per control point).</summary>
    private const int StepsPerPoint = 400;

    private readonly int _degree;
    private readonly double[] _px;
    private readonly double[] _py;
    private readonly double[] _w;
    private readonly double[] _knots;
    private readonly double _u0;
    private readonly double _u1;

    /// <summary>Cumulative arc length at <see cref="_table"/>'s parameters.</summary>
    private readonly double[] _lengths;

    /// <summary>Parameters where the arc length was measured, from u0 to u1.</summary>
    private readonly double[] _table;

    public NurbsSegment(int degree, IReadOnlyList<(double X, double Y, double Weight)> points, IReadOnlyList<double> knots)
    {
        if (degree is < 1 or > 3)
        {
            throw ParameterRange.Invalid(nameof(degree), $"PathSegment.Nurbs: degree must be 1, 2 or 3; it is {degree}");
        }

        int n = points.Count;
        if (n < degree + 1)
        {
            throw ParameterRange.Invalid(nameof(points), $"PathSegment.Nurbs: a degree-{degree} curve needs at least {degree + 1} control points; it has {n}");
        }

        if (knots.Count != n + degree + 1)
        {
            throw ParameterRange.Invalid(nameof(knots), $"PathSegment.Nurbs: the knot vector must have controlPoints + degree + 1 = {n + degree + 1} values; it has {knots.Count}");
        }

        _degree = degree;
        _px = new double[n];
        _py = new double[n];
        _w = new double[n];
        for (int i = 0; i < n; i++)
        {
            (double x, double y, double w) = points[i];
            if (!(Math.Abs(x) <= MaxCoordinate && Math.Abs(y) <= MaxCoordinate))
            {
                throw ParameterRange.Invalid(nameof(points), $"PathSegment.Nurbs: control point {i} ({x}, {y}) must have finite coordinates within ±{MaxCoordinate} mm");
            }

            if (!(w > 0 && double.IsFinite(w)))
            {
                throw ParameterRange.Invalid(nameof(points), $"PathSegment.Nurbs: control point {i} has weight {w}; weights must be positive and finite");
            }

            (_px[i], _py[i], _w[i]) = (x, y, w);
        }

        _knots = new double[knots.Count];
        for (int i = 0; i < knots.Count; i++)
        {
            double k = knots[i];
            if (!double.IsFinite(k) || (i > 0 && k < _knots[i - 1]))
            {
                throw ParameterRange.Invalid(nameof(knots), $"PathSegment.Nurbs: knot {i} is {k}; the knot vector must be finite and non-decreasing");
            }

            _knots[i] = k;
        }

        _u0 = _knots[degree];
        _u1 = _knots[n];
        if (!(_u1 > _u0))
        {
            throw ParameterRange.Invalid(nameof(knots), $"PathSegment.Nurbs: the curve's knot range [{_u0}, {_u1}] (knots[degree] to knots[controlPoints]) is empty");
        }

        int steps = Math.Min(MaxSamples, StepsPerPoint * n);
        _table = new double[steps + 1];
        _lengths = new double[steps + 1];
        (double px, double py) = Evaluate(_u0);
        for (int i = 0; i <= steps; i++)
        {
            double u = _u0 + ((_u1 - _u0) * i / steps);
            (double x, double y) = Evaluate(u);
            _table[i] = u;
            _lengths[i] = i == 0 ? 0 : _lengths[i - 1] + Math.Sqrt(((x - px) * (x - px)) + ((y - py) * (y - py)));
            (px, py) = (x, y);
        }

        Length = _lengths[^1];
        if (!(Length > 1e-3))
        {
            throw ParameterRange.Invalid(nameof(points), "PathSegment.Nurbs: the curve has no length (its control points coincide)");
        }
    }

    public override double Length { get; }

    public override double StartHeading => HeadingAt(_u0 + (1e-6 * (_u1 - _u0)));

    public override double EndHeading => HeadingAt(_u1 - (1e-6 * (_u1 - _u0)));

    public override (double X, double Y) PointAt(double s) => Evaluate(ParameterAt(s));

    internal override void Sample(double spacing, SampleBuffer into)
    {
        int n = Steps(Length, spacing);
        for (int i = 0; i <= n; i++)
        {
            double u = ParameterAt(Length * i / n);
            (double x, double y) = Evaluate(u);
            (double heading, double curvature) = Differential(u);
            into.Add(x, y, heading, curvature);
        }
    }

    /// <summary>The parameter at arc length <paramref name="s"/>, interpolated in the length table.</summary>
    private double ParameterAt(double s)
    {
        s = Math.Clamp(s, 0, Length);
        int hi = Array.BinarySearch(_lengths, s);
        if (hi >= 0)
        {
            return _table[hi];
        }

        hi = ~hi;
        if (hi >= _lengths.Length)
        {
            return _u1;
        }

        int lo = hi - 1;
        double span = _lengths[hi] - _lengths[lo];
        double f = span > 0 ? (s - _lengths[lo]) / span : 0;
        return _table[lo] + (f * (_table[hi] - _table[lo]));
    }

    private double HeadingAt(double u) => Differential(u).Heading;

    /// <summary>Heading and signed curvature from central differences of the curve in its parameter.</summary>
    private (double Heading, double Curvature) Differential(double u)
    {
        double h = 1e-4 * (_u1 - _u0);
        double ua = Math.Max(_u0, u - h);
        double ub = Math.Min(_u1, u + h);
        double um = (ua + ub) / 2;
        (double xa, double ya) = Evaluate(ua);
        (double xm, double ym) = Evaluate(um);
        (double xb, double yb) = Evaluate(ub);
        double half = (ub - ua) / 2;
        double dx = (xb - xa) / (2 * half);
        double dy = (yb - ya) / (2 * half);
        double ddx = (xb - (2 * xm) + xa) / (half * half);
        double ddy = (yb - (2 * ym) + ya) / (half * half);
        double speed = Math.Sqrt((dx * dx) + (dy * dy));
        double curvature = speed > 1e-12 ? ((dx * ddy) - (dy * ddx)) / (speed * speed * speed) : 0;
        return (Math.Atan2(dy, dx), curvature);
    }

    /// <summary>The point at parameter <paramref name="u"/> (de Boor in homogeneous coordinates).</summary>
    private (double X, double Y) Evaluate(double u)
    {
        int p = _degree;
        int k = FindSpan(u);
        Span<double> dx = stackalloc double[4];
        Span<double> dy = stackalloc double[4];
        Span<double> dw = stackalloc double[4];
        for (int j = 0; j <= p; j++)
        {
            int i = j + k - p;
            dw[j] = _w[i];
            dx[j] = _px[i] * _w[i];
            dy[j] = _py[i] * _w[i];
        }

        for (int r = 1; r <= p; r++)
        {
            for (int j = p; j >= r; j--)
            {
                int i = j + k - p;
                double denom = _knots[i + p - r + 1] - _knots[i];
                double a = denom > 0 ? (u - _knots[i]) / denom : 0;
                dx[j] = ((1 - a) * dx[j - 1]) + (a * dx[j]);
                dy[j] = ((1 - a) * dy[j - 1]) + (a * dy[j]);
                dw[j] = ((1 - a) * dw[j - 1]) + (a * dw[j]);
            }
        }

        return (dx[p] / dw[p], dy[p] / dw[p]);
    }

    /// <summary>The knot span index k with knots[k] ≤ u &lt; knots[k+1], within [degree, n−1].</summary>
    private int FindSpan(double u)
    {
        int n = _px.Length;
        if (u >= _knots[n])
        {
            int last = n - 1;
            while (last > _degree && _knots[last] >= _knots[n])
            {
                last--;
            }

            return last;
        }

        int lo = _degree;
        int hi = n;
        while (hi - lo > 1)
        {
            int mid = (lo + hi) / 2;
            if (u < _knots[mid])
            {
                hi = mid;
            }
            else
            {
                lo = mid;
            }
        }

        return lo;
    }
}
