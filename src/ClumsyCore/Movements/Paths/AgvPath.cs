namespace ClumsyCore;

/// <summary>
/// A path for <see cref="SteeringPathFollowing"/>: consecutive <see cref="PathSegment"/>s, each starting
/// where the one before ends, sampled once every <see cref="Spacing"/> mm of arc length with position,
/// heading of travel and curvature, so that following it costs no geometry and no allocation per tick.
/// </summary>
/// <remarks>
/// A joint whose headings differ by more than <see cref="SharpJointAngle"/> is a sharp joint (not
/// tangent-continuous): the movement slows down to take it. Immutable once made; any thread may read it.
/// </remarks>
public sealed class AgvPath
{
    /// <summary>Distance between samples, mm.</summary>
    public const double Spacing = 5;

    /// <summary>Largest heading change at a joint that still counts as tangent-continuous, rad (about 1.1°).</summary>
    public const double SharpJointAngle = 0.02;

    /// <summary>Largest gap between the end of a segment and the start of the next, mm.</summary>
    public const double MaxJointGap = 1;

    private readonly double[] _s;
    private readonly double[] _x;
    private readonly double[] _y;
    private readonly double[] _heading;
    private readonly double[] _curvature;
    private readonly int[] _sharpJoints;

    /// <summary>Makes a path of <paramref name="segments"/>, which must join end to start.</summary>
    /// <param name="segments">At least one segment.</param>
    /// <exception cref="ArgumentNullException"><paramref name="segments"/> or one of them is null.</exception>
    /// <exception cref="ArgumentException">No segment, or a segment does not start where the one before ends (the message names both).</exception>
    public AgvPath(IEnumerable<PathSegment> segments)
    {
        ArgumentNullException.ThrowIfNull(segments);
        PathSegment[] list = [.. segments];
        if (list.Length == 0)
        {
            throw ParameterRange.Invalid(nameof(segments), "AgvPath: a path needs at least one segment");
        }

        var buffer = new SampleBuffer();
        var sharp = new List<int>();
        for (int i = 0; i < list.Length; i++)
        {
            PathSegment seg = list[i] ?? throw new ArgumentNullException(nameof(segments), $"AgvPath: segment {i} is null.");
            if (i > 0)
            {
                (double ex, double ey) = list[i - 1].End;
                (double sx, double sy) = seg.Start;
                double gap = Math.Sqrt(((sx - ex) * (sx - ex)) + ((sy - ey) * (sy - ey)));
                if (!(gap <= MaxJointGap))
                {
                    throw ParameterRange.Invalid(
                        nameof(segments),
                        $"AgvPath: segment {i} starts at ({sx:0.###}, {sy:0.###}) but segment {i - 1} ends at ({ex:0.###}, {ey:0.###}), {gap:0.###} mm away; consecutive segments must join (within {MaxJointGap} mm)");
                }

                double turn = Math.Abs(Math.IEEERemainder(seg.StartHeading - list[i - 1].EndHeading, 2 * Math.PI));
                buffer.RemoveLast(); // the joint is sampled once, by the segment that starts there
                if (turn > SharpJointAngle)
                {
                    sharp.Add(buffer.Count);
                }
            }

            seg.Sample(Spacing, buffer);
        }

        int n = buffer.Count;
        _x = [.. buffer.X];
        _y = [.. buffer.Y];
        _heading = [.. buffer.Heading];
        _curvature = [.. buffer.Curvature];
        _s = ArcLengths(_x, _y);
        _sharpJoints = [.. sharp];
        Segments = list;
        Length = _s[^1];
    }

    /// <summary>
    /// A copy of <paramref name="source"/> whose sharp joints are rounded with arcs of (at most)
    /// <paramref name="radius"/>, tangent to the pieces either side, so a vehicle that cannot turn on
    /// the spot can follow it; the arc is made smaller where the pieces beside a joint are short.
    /// </summary>
    private AgvPath(AgvPath source, double radius)
    {
        var buffer = new SampleBuffer();
        int from = 0;
        int n = source._s.Length;
        for (int k = 0; k < source._sharpJoints.Length; k++)
        {
            int j = source._sharpJoints[k];
            double before = source._heading[Math.Max(0, j - 1)];
            double after = source._heading[Math.Min(n - 1, j + 1)];
            double turn = Math.IEEERemainder(after - before, 2 * Math.PI);
            double half = Math.Min(Math.Abs(turn), 3.0) / 2;

            // Room either side: half the way to the neighbouring joints (or all the way to the ends).
            double prevS = k > 0 ? (source._s[source._sharpJoints[k - 1]] + source._s[j]) / 2 : source._s[0];
            double nextS = k + 1 < source._sharpJoints.Length ? (source._s[j] + source._s[source._sharpJoints[k + 1]]) / 2 : source._s[n - 1];
            double d = Math.Min(radius * Math.Tan(half), Math.Min(source._s[j] - prevS, nextS - source._s[j]) * 0.9);
            double r = d / Math.Tan(half);
            int a = j;
            while (a > from && source._s[j] - source._s[a] < d)
            {
                a--;
            }

            int b = j;
            while (b < n - 1 && source._s[b] - source._s[j] < d)
            {
                b++;
            }

            for (int i = from; i < a; i++)
            {
                buffer.Add(source._x[i], source._y[i], source._heading[i], source._curvature[i]);
            }

            // The arc from the tangent point before the joint to the one after it.
            double ax = source._x[j] - (d * Math.Cos(before));
            double ay = source._y[j] - (d * Math.Sin(before));
            double side = Math.Sign(turn);
            double cx = ax - (side * r * Math.Sin(before));
            double cy = ay + (side * r * Math.Cos(before));
            double a0 = Math.Atan2(ay - cy, ax - cx);
            int steps = Math.Max(2, (int)Math.Ceiling(r * Math.Abs(2 * half) / Spacing));
            for (int i = 0; i <= steps; i++)
            {
                double ang = a0 + (side * 2 * half * i / steps);
                buffer.Add(cx + (r * Math.Cos(ang)), cy + (r * Math.Sin(ang)), before + (side * 2 * half * i / steps), side / r);
            }

            from = b + 1;
        }

        for (int i = from; i < n; i++)
        {
            buffer.Add(source._x[i], source._y[i], source._heading[i], source._curvature[i]);
        }

        (_x, _y, _heading, _curvature) = ([.. buffer.X], [.. buffer.Y], [.. buffer.Heading], [.. buffer.Curvature]);
        _s = ArcLengths(_x, _y);
        _sharpJoints = [];
        Segments = source.Segments;
        Length = _s[^1];
    }

    /// <summary>Makes a path of <paramref name="segments"/>.</summary>
    /// <param name="segments">At least one segment.</param>
    public AgvPath(params PathSegment[] segments)
        : this((IEnumerable<PathSegment>)segments)
    {
    }

    /// <summary>The segments, in order.</summary>
    public IReadOnlyList<PathSegment> Segments { get; }

    /// <summary>The path's length, mm.</summary>
    public double Length { get; }

    /// <summary>The start point, mm.</summary>
    public (double X, double Y) Start => (_x[0], _y[0]);

    /// <summary>The end point, mm.</summary>
    public (double X, double Y) End => (_x[^1], _y[^1]);

    /// <summary>The heading of travel at the start, rad.</summary>
    public double StartHeading => _heading[0];

    /// <summary>How many joints are sharp (not tangent-continuous).</summary>
    public int SharpJointCount => _sharpJoints.Length;

    /// <summary>
    /// This path with every sharp joint rounded by an arc of at most <paramref name="radius"/> mm (smaller
    /// where the pieces beside the joint are short); the path itself when it has no sharp joint.
    /// </summary>
    /// <param name="radius">mm; 1 – 1e6.</param>
    /// <returns>The rounded path, with no sharp joint.</returns>
    /// <exception cref="ArgumentOutOfRangeException"><paramref name="radius"/> is out of range.</exception>
    public AgvPath WithRoundedCorners(double radius)
    {
        if (!(radius >= 1 && radius <= 1e6))
        {
            throw ParameterRange.OutOfRange(nameof(radius), radius, $"AgvPath.WithRoundedCorners: radius must be between 1 and 1000000 mm; it is {radius}");
        }

        return _sharpJoints.Length == 0 ? this : new AgvPath(this, radius);
    }

    /// <summary>Samples, for the movement.</summary>
    internal int Count => _s.Length;

    internal ReadOnlySpan<double> S => _s;

    internal ReadOnlySpan<double> X => _x;

    internal ReadOnlySpan<double> Y => _y;

    internal ReadOnlySpan<double> Heading => _heading;

    internal ReadOnlySpan<double> Curvature => _curvature;

    internal ReadOnlySpan<int> SharpJoints => _sharpJoints;

    /// <summary>
    /// The signed distance from (x, y) to the nearest point of the path, mm (positive left of the
    /// direction of travel), searching the whole path. For telemetry and tests; the movement searches
    /// near its last position instead.
    /// </summary>
    /// <param name="x">mm.</param>
    /// <param name="y">mm.</param>
    /// <returns>Cross-track distance, mm.</returns>
    public double CrossTrack(double x, double y)
    {
        double best = double.PositiveInfinity;
        double signed = 0;
        for (int i = 0; i + 1 < _s.Length; i++)
        {
            (double d, double e, _) = ToChord(i, x, y);
            if (d < best)
            {
                best = d;
                signed = e;
            }
        }

        return signed;
    }

    /// <summary>
    /// Projects (x, y) on the path near sample <paramref name="hint"/> (updated): the chord
    /// i → i+1 closest to the point within a walk from the hint. Returns arc length, signed
    /// cross-track error and the chord's index.
    /// </summary>
    internal (double S, double CrossTrack, int Index) Project(double x, double y, ref int hint)
    {
        int last = _s.Length - 2;
        int i = Math.Clamp(hint, 0, last);
        (double best, double e, double t) = ToChord(i, x, y);
        for (int step = 0; step < 4000 && i < last; step++)
        {
            (double d, double e2, double t2) = ToChord(i + 1, x, y);
            if (d > best + 1e-9)
            {
                break;
            }

            (i, best, e, t) = (i + 1, d, e2, t2);
        }

        for (int step = 0; step < 4000 && i > 0; step++)
        {
            (double d, double e2, double t2) = ToChord(i - 1, x, y);
            if (d >= best)
            {
                break;
            }

            (i, best, e, t) = (i - 1, d, e2, t2);
        }

        hint = i;
        return (_s[i] + (t * (_s[i + 1] - _s[i])), e, i);
    }

    /// <summary>Sample index at or before arc length <paramref name="s"/>, searching from <paramref name="from"/>.</summary>
    internal int IndexAt(double s, int from)
    {
        int i = Math.Clamp(from, 0, _s.Length - 1);
        while (i + 1 < _s.Length && _s[i + 1] <= s)
        {
            i++;
        }

        while (i > 0 && _s[i] > s)
        {
            i--;
        }

        return i;
    }

    private static double[] ArcLengths(double[] x, double[] y)
    {
        var s = new double[x.Length];
        for (int i = 1; i < x.Length; i++)
        {
            double dx = x[i] - x[i - 1];
            double dy = y[i] - y[i - 1];
            s[i] = s[i - 1] + Math.Sqrt((dx * dx) + (dy * dy));
        }

        return s;
    }

    /// <summary>Distance to chord i (clamped), the signed cross-track error and the fraction along it.</summary>
    private (double Distance, double CrossTrack, double T) ToChord(int i, double x, double y)
    {
        double ax = _x[i];
        double ay = _y[i];
        double dx = _x[i + 1] - ax;
        double dy = _y[i + 1] - ay;
        double len2 = (dx * dx) + (dy * dy);
        double t = len2 > 0 ? Math.Clamp((((x - ax) * dx) + ((y - ay) * dy)) / len2, 0, 1) : 0;
        double px = ax + (t * dx) - x;
        double py = ay + (t * dy) - y;
        double distance = Math.Sqrt((px * px) + (py * py));
        double cross = (dx * (y - ay)) - (dy * (x - ax));
        return (distance, cross >= 0 ? distance : -distance, t);
    }
}
