namespace ClumsyCore;

/// <summary>
/// One piece of a path for <see cref="SteeringPathFollowing"/>: a straight line, a circular arc or a
/// NURBS curve, in millimetres. Segments are immutable; create them with <see cref="Line"/>,
/// <see cref="Arc"/>, <see cref="ArcThrough"/> or <see cref="Nurbs"/>, which check their arguments.
/// </summary>
/// <remarks>
/// A segment is sampled once, densely, when the movement's sequence is made (<see cref="Sample"/>); the
/// control loop then works on those samples only, so nothing is computed or allocated per tick.
/// Instances are immutable and may be shared between threads and movements.
/// </remarks>
public abstract class PathSegment
{
    /// <summary>Largest |coordinate| accepted, mm (1,000 km): differences and lengths stay finite.</summary>
    public const double MaxCoordinate = 1e9;

    /// <summary>Largest number of samples one segment may make (a path this long is an input error).</summary>
    internal const int MaxSamples = 2_000_000;

    private protected PathSegment()
    {
    }

    /// <summary>The segment's length along the curve, mm.</summary>
    public abstract double Length { get; }

    /// <summary>Where the segment starts, mm.</summary>
    public (double X, double Y) Start => PointAt(0);

    /// <summary>Where the segment ends, mm.</summary>
    public (double X, double Y) End => PointAt(Length);

    /// <summary>The heading of travel where the segment starts, rad.</summary>
    public abstract double StartHeading { get; }

    /// <summary>The heading of travel where the segment ends, rad.</summary>
    public abstract double EndHeading { get; }

    /// <summary>A straight line from (x0, y0) to (x1, y1).</summary>
    /// <param name="x0">Start X, mm.</param>
    /// <param name="y0">Start Y, mm.</param>
    /// <param name="x1">End X, mm.</param>
    /// <param name="y1">End Y, mm.</param>
    /// <returns>The segment.</returns>
    /// <exception cref="ArgumentOutOfRangeException">A coordinate is not finite or beyond ±<see cref="MaxCoordinate"/>.</exception>
    /// <exception cref="ArgumentException">The two points are the same.</exception>
    public static PathSegment Line(double x0, double y0, double x1, double y1)
    {
        RequireCoordinate(x0, nameof(x0));
        RequireCoordinate(y0, nameof(y0));
        RequireCoordinate(x1, nameof(x1));
        RequireCoordinate(y1, nameof(y1));
        return new LineSegment(x0, y0, x1, y1);
    }

    /// <summary>
    /// A circular arc around (cx, cy) of <paramref name="radius"/>, from the angle
    /// <paramref name="startAngle"/> to <paramref name="endAngle"/> (rad, measured from +x):
    /// counter-clockwise when end &gt; start, clockwise when end &lt; start.
    /// </summary>
    /// <param name="cx">Centre X, mm.</param>
    /// <param name="cy">Centre Y, mm.</param>
    /// <param name="radius">Radius, mm; 10 – 1e7.</param>
    /// <param name="startAngle">Angle of the start point on the circle, rad.</param>
    /// <param name="endAngle">Angle of the end point, rad; |end − start| ≤ 2π.</param>
    /// <returns>The segment.</returns>
    /// <exception cref="ArgumentOutOfRangeException">An argument is out of range (the message names it).</exception>
    public static PathSegment Arc(double cx, double cy, double radius, double startAngle, double endAngle)
    {
        RequireCoordinate(cx, nameof(cx));
        RequireCoordinate(cy, nameof(cy));
        if (!(radius >= 10 && radius <= 1e7))
        {
            throw ParameterRange.OutOfRange(nameof(radius), radius, $"PathSegment.Arc: radius must be between 10 and 10000000 mm; it is {radius}");
        }

        RequireAngle(startAngle, nameof(startAngle));
        RequireAngle(endAngle, nameof(endAngle));
        double sweep = endAngle - startAngle;
        if (!(Math.Abs(sweep) > 1e-9 && Math.Abs(sweep) <= (2 * Math.PI) + 1e-9))
        {
            throw ParameterRange.OutOfRange(nameof(endAngle), endAngle, $"PathSegment.Arc: the sweep endAngle − startAngle must be non-zero and at most 2π in size; it is {sweep} rad");
        }

        return new ArcSegment(cx, cy, radius, startAngle, sweep);
    }

    /// <summary>
    /// The arc of <paramref name="radius"/> from (x0, y0) to (x1, y1), turning left
    /// (<paramref name="counterClockwise"/>) or right, the shorter of the two such arcs.
    /// </summary>
    /// <param name="x0">Start X, mm.</param>
    /// <param name="y0">Start Y, mm.</param>
    /// <param name="x1">End X, mm.</param>
    /// <param name="y1">End Y, mm.</param>
    /// <param name="radius">Radius, mm; at least half the distance between the points.</param>
    /// <param name="counterClockwise">True to turn left.</param>
    /// <returns>The segment.</returns>
    /// <exception cref="ArgumentOutOfRangeException">A coordinate or the radius is out of range.</exception>
    /// <exception cref="ArgumentException">The points are the same, or too far apart for the radius.</exception>
    public static PathSegment ArcThrough(double x0, double y0, double x1, double y1, double radius, bool counterClockwise)
    {
        RequireCoordinate(x0, nameof(x0));
        RequireCoordinate(y0, nameof(y0));
        RequireCoordinate(x1, nameof(x1));
        RequireCoordinate(y1, nameof(y1));
        double dx = x1 - x0;
        double dy = y1 - y0;
        double chord = Math.Sqrt((dx * dx) + (dy * dy));
        if (!(chord > 1e-3))
        {
            throw ParameterRange.Invalid(nameof(x1), $"PathSegment.ArcThrough: start and end are the same point ({x0}, {y0})");
        }

        if (!(radius >= chord / 2 * (1 - 1e-12)))
        {
            throw ParameterRange.Invalid(nameof(radius), $"PathSegment.ArcThrough: radius {radius} mm is less than half the distance between the points ({chord / 2:0.###} mm)");
        }

        double h = Math.Sqrt(Math.Max(0, (radius * radius) - (chord * chord / 4)));
        double side = counterClockwise ? 1 : -1;

        // The centre lies to the left of the chord for a left turn (the shorter arc).
        double cx = ((x0 + x1) / 2) - (side * h * dy / chord);
        double cy = ((y0 + y1) / 2) + (side * h * dx / chord);
        double a0 = Math.Atan2(y0 - cy, x0 - cx);
        double a1 = Math.Atan2(y1 - cy, x1 - cx);
        double sweep = Math.IEEERemainder(a1 - a0, 2 * Math.PI);
        if (counterClockwise && sweep <= 0)
        {
            sweep += 2 * Math.PI;
        }
        else if (!counterClockwise && sweep >= 0)
        {
            sweep -= 2 * Math.PI;
        }

        return Arc(cx, cy, radius, a0, a0 + sweep);
    }

    /// <summary>
    /// A NURBS curve as VDA 5050 defines an edge's trajectory: <paramref name="degree"/> 1–3, control
    /// points with weights, and a non-decreasing knot vector of <c>points + degree + 1</c> values.
    /// The curve runs over the knot range [knots[degree], knots[points]].
    /// </summary>
    /// <param name="degree">1, 2 or 3.</param>
    /// <param name="controlPoints">(x mm, y mm, weight &gt; 0); at least degree + 1 of them.</param>
    /// <param name="knots">The knot vector.</param>
    /// <returns>The segment.</returns>
    /// <exception cref="ArgumentNullException">An array is null.</exception>
    /// <exception cref="ArgumentException">The curve is malformed (the message says how).</exception>
    public static PathSegment Nurbs(int degree, IReadOnlyList<(double X, double Y, double Weight)> controlPoints, IReadOnlyList<double> knots)
    {
        ArgumentNullException.ThrowIfNull(controlPoints);
        ArgumentNullException.ThrowIfNull(knots);
        return new NurbsSegment(degree, controlPoints, knots);
    }

    /// <summary>The point at distance <paramref name="s"/> along the segment (clamped to it), mm.</summary>
    /// <param name="s">mm from the start.</param>
    /// <returns>The point.</returns>
    public abstract (double X, double Y) PointAt(double s);

    /// <summary>
    /// Appends samples of the segment, every at most <paramref name="spacing"/> mm of arc length, to the
    /// lists: position, heading of travel and signed curvature (1/mm, positive turning left). The first
    /// sample is the start; the end is included.
    /// </summary>
    internal abstract void Sample(double spacing, SampleBuffer into);

    private static void RequireCoordinate(double value, string name)
    {
        if (!(Math.Abs(value) <= MaxCoordinate))
        {
            throw ParameterRange.OutOfRange(name, value, $"PathSegment: {name} must be a finite number of mm within ±{MaxCoordinate}; it is {value}");
        }
    }

    private static void RequireAngle(double value, string name)
    {
        if (!(Math.Abs(value) <= 100))
        {
            throw ParameterRange.OutOfRange(name, value, $"PathSegment.Arc: {name} must be a finite angle within ±100 rad; it is {value}");
        }
    }

    /// <summary>A straight segment.</summary>
    private sealed class LineSegment : PathSegment
    {
        private readonly double _x0;
        private readonly double _y0;
        private readonly double _ux;
        private readonly double _uy;

        public LineSegment(double x0, double y0, double x1, double y1)
        {
            double dx = x1 - x0;
            double dy = y1 - y0;
            double length = Math.Sqrt((dx * dx) + (dy * dy));
            if (!(length > 1e-3))
            {
                throw ParameterRange.Invalid(nameof(x1), $"PathSegment.Line: start and end are the same point ({x0}, {y0})");
            }

            (_x0, _y0, _ux, _uy, Length) = (x0, y0, dx / length, dy / length, length);
        }

        public override double Length { get; }

        public override double StartHeading => Math.Atan2(_uy, _ux);

        public override double EndHeading => StartHeading;

        public override (double X, double Y) PointAt(double s)
        {
            s = Math.Clamp(s, 0, Length);
            return (_x0 + (_ux * s), _y0 + (_uy * s));
        }

        internal override void Sample(double spacing, SampleBuffer into)
        {
            int n = Steps(Length, spacing);
            double h = StartHeading;
            for (int i = 0; i <= n; i++)
            {
                (double x, double y) = PointAt(Length * i / n);
                into.Add(x, y, h, 0);
            }
        }
    }

    /// <summary>A circular arc.</summary>
    private sealed class ArcSegment(double cx, double cy, double radius, double start, double sweep) : PathSegment
    {
        public override double Length { get; } = radius * Math.Abs(sweep);

        public override double StartHeading => start + (Math.Sign(sweep) * Math.PI / 2);

        public override double EndHeading => start + sweep + (Math.Sign(sweep) * Math.PI / 2);

        public override (double X, double Y) PointAt(double s)
        {
            double a = start + (sweep * Math.Clamp(s, 0, Length) / Length);
            return (cx + (radius * Math.Cos(a)), cy + (radius * Math.Sin(a)));
        }

        internal override void Sample(double spacing, SampleBuffer into)
        {
            int n = Steps(Length, spacing);
            double turn = Math.Sign(sweep);
            for (int i = 0; i <= n; i++)
            {
                double a = start + (sweep * i / n);
                into.Add(cx + (radius * Math.Cos(a)), cy + (radius * Math.Sin(a)), a + (turn * Math.PI / 2), turn / radius);
            }
        }
    }

    /// <summary>The number of equal steps of at most <paramref name="spacing"/> over <paramref name="length"/>.</summary>
    private protected static int Steps(double length, double spacing)
    {
        double n = Math.Ceiling(length / spacing);
        if (n > MaxSamples)
        {
            throw ParameterRange.Invalid(null, $"PathSegment: a segment of {length:0} mm is too long to sample every {spacing} mm (more than {MaxSamples} samples)");
        }

        return Math.Max(1, (int)n);
    }
}
