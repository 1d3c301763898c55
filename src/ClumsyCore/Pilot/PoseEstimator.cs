namespace ClumsyCore;

/// <summary>
/// Brings a slow, late localisation up to date with odometry: the pose a movement reads each cycle is
/// the vehicle's odometry pose, corrected by the localisation fixes as they arrive.
/// </summary>
/// <remarks>
/// <para><b>Why.</b> A laser localisation reports at 10–25 Hz, and each fix describes where the vehicle
/// was when the scan was taken, 30–60 ms before the fix arrives. A movement steering at 50 Hz on such a
/// fix steers on a pose up to a tenth of a second old: at 1 m/s that is 100 mm behind, and in a curve
/// the heading is stale too. Odometry (wheel encoder and steering encoder, integrated by the drive) is
/// fast and smooth but drifts. This type combines the two the way AGV controllers commonly do.</para>
/// <para><b>How.</b> The pilot feeds its odometry pose (in the odometry's own frame, which may be
/// anywhere) with <see cref="AddOdometry"/> at a steady rate, at least every few ticks; the estimator
/// keeps a short history of them. The estimate is a rigid correction <c>T</c> (a rotation and a
/// translation) applied to the odometry pose: <c>estimate = T ∘ odometry</c>. When a fix arrives
/// (<see cref="AddFix"/>, time-stamped with when it was measured), the odometry pose <i>at that
/// instant</i> is interpolated from the history, so the latency is undone exactly up to the odometry's
/// drift over the latency; the error between the fix and <c>T ∘ odometry(t_fix)</c> is then corrected by
/// the fraction <see cref="Gain"/>, which smooths the fixes' noise and spreads a localisation jump over
/// a few fixes instead of passing it on as a step (1: each fix is taken as it is). Between fixes the
/// estimate moves with the odometry, so it is as smooth as the encoders.</para>
/// <para><b>Limits.</b> A fix older than the history is corrected against the oldest odometry pose kept
/// (the history holds <see cref="Capacity"/> samples: at 100 Hz and the default 256, 2.5 s). A fix that is
/// not newer than the previous one is ignored. Odometry that slips (the wheels skid sideways in a curve)
/// is corrected only as fast as the fixes and the gain allow.</para>
/// <para><b>Cost and threads.</b> Nothing is allocated after construction. Not thread-safe: the pilot
/// that owns it calls it under its own lock.</para>
/// </remarks>
public sealed class PoseEstimator
{
    private readonly long[] _t;
    private readonly double[] _x;
    private readonly double[] _y;
    private readonly double[] _h;
    private int _count;
    private int _newest = -1;

    // The correction T: rotate by _ch (about the odometry frame's origin), then translate by (_cx, _cy).
    private double _cx;
    private double _cy;
    private double _ch;
    private double _cos = 1;
    private double _sin;
    private long _lastFix = long.MinValue;
    private bool _hasFix;

    /// <summary>Creates an estimator with no history and no correction (the estimate is the odometry pose).</summary>
    /// <param name="gain">The fraction of each fix's error that is corrected, (0, 1]. Default 0.5.</param>
    /// <param name="capacity">How many odometry samples are kept, 2 – 100000. Default 256.</param>
    /// <exception cref="ArgumentOutOfRangeException">A parameter is out of range or not a number.</exception>
    public PoseEstimator(double gain = 0.5, int capacity = 256)
    {
        if (!(gain > 0 && gain <= 1))
        {
            throw new ArgumentOutOfRangeException(nameof(gain), gain, "PoseEstimator: the gain must be greater than 0 and at most 1.");
        }

        ArgumentOutOfRangeException.ThrowIfLessThan(capacity, 2);
        ArgumentOutOfRangeException.ThrowIfGreaterThan(capacity, 100_000);
        Gain = gain;
        Capacity = capacity;
        _t = new long[capacity];
        _x = new double[capacity];
        _y = new double[capacity];
        _h = new double[capacity];
    }

    /// <summary>The fraction of each fix's error that is corrected.</summary>
    public double Gain { get; }

    /// <summary>How many odometry samples are kept.</summary>
    public int Capacity { get; }

    /// <summary>Whether a fix has been taken since construction or <see cref="Reset"/>.</summary>
    public bool HasFix => _hasFix;

    /// <summary>Adds an odometry sample. Samples must come in time order; one not newer than the last replaces it.</summary>
    /// <param name="odometry">The odometry pose, in the odometry's frame, time-stamped.</param>
    /// <exception cref="ArgumentException">A coordinate or the heading is not finite.</exception>
    public void AddOdometry(Pose odometry)
    {
        RequireFinite(odometry, nameof(odometry));
        int slot = _newest;
        if (_count == 0 || odometry.Timestamp > _t[_newest])
        {
            slot = (_newest + 1) % Capacity;
            _newest = slot;
            _count = Math.Min(_count + 1, Capacity);
            _t[slot] = odometry.Timestamp;
        }

        _x[slot] = odometry.X;
        _y[slot] = odometry.Y;
        _h[slot] = odometry.Heading;
    }

    /// <summary>
    /// Takes a localisation fix. The first fix (and the first after <see cref="Reset"/>) is taken as it
    /// is; each later one corrects the estimate by <see cref="Gain"/> of its error.
    /// </summary>
    /// <param name="fix">The pose the localisation measured, time-stamped with when it was measured.</param>
    /// <returns>False when it was ignored: no odometry yet, or not newer than the previous fix.</returns>
    /// <exception cref="ArgumentException">A coordinate or the heading is not finite.</exception>
    public bool AddFix(Pose fix)
    {
        RequireFinite(fix, nameof(fix));
        if (_count == 0 || (_hasFix && fix.Timestamp <= _lastFix))
        {
            return false;
        }

        (double ox, double oy, double oh) = OdometryAt(fix.Timestamp);
        double px = (_cos * ox) - (_sin * oy) + _cx;
        double py = (_sin * ox) + (_cos * oy) + _cy;
        double ph = oh + _ch;
        double k = _hasFix ? Gain : 1;
        double tx = px + (k * (fix.X - px));
        double ty = py + (k * (fix.Y - py));
        double th = ph + (k * Math.IEEERemainder(fix.Heading - ph, 2 * Math.PI));

        // The new correction maps odometry(t_fix) onto the corrected pose (tx, ty, th).
        _ch = Math.IEEERemainder(th - oh, 2 * Math.PI);
        _cos = Math.Cos(_ch);
        _sin = Math.Sin(_ch);
        _cx = tx - ((_cos * ox) - (_sin * oy));
        _cy = ty - ((_sin * ox) + (_cos * oy));
        _lastFix = fix.Timestamp;
        _hasFix = true;
        return true;
    }

    /// <summary>The estimated pose for an odometry pose: the correction applied to it (the odometry pose itself before the first fix).</summary>
    /// <param name="odometry">The odometry pose now (it need not be in the history).</param>
    /// <returns>The estimate, with <paramref name="odometry"/>'s timestamp; the heading within ±π.</returns>
    public Pose Correct(Pose odometry) => new(
        (_cos * odometry.X) - (_sin * odometry.Y) + _cx,
        (_sin * odometry.X) + (_cos * odometry.Y) + _cy,
        Math.IEEERemainder(odometry.Heading + _ch, 2 * Math.PI),
        odometry.Timestamp);

    /// <summary>Forgets the history and the correction (after the vehicle was moved by hand, or relocalised).</summary>
    public void Reset()
    {
        _count = 0;
        _newest = -1;
        _cx = _cy = _ch = _sin = 0;
        _cos = 1;
        _hasFix = false;
        _lastFix = long.MinValue;
    }

    /// <summary>The odometry pose at <paramref name="t"/>, linearly interpolated from the history; clamped to its ends.</summary>
    private (double X, double Y, double H) OdometryAt(long t)
    {
        int i = _newest;
        if (t >= _t[i])
        {
            return (_x[i], _y[i], _h[i]);
        }

        for (int n = 1; n < _count; n++)
        {
            int j = (i - 1 + Capacity) % Capacity;
            if (_t[j] <= t)
            {
                double f = (double)(t - _t[j]) / (_t[i] - _t[j]);
                return (
                    _x[j] + (f * (_x[i] - _x[j])),
                    _y[j] + (f * (_y[i] - _y[j])),
                    _h[j] + (f * Math.IEEERemainder(_h[i] - _h[j], 2 * Math.PI)));
            }

            i = j;
        }

        return (_x[i], _y[i], _h[i]); // older than the history: its oldest sample
    }

    private static void RequireFinite(Pose p, string name)
    {
        if (!double.IsFinite(p.X) || !double.IsFinite(p.Y) || !double.IsFinite(p.Heading))
        {
            throw new ArgumentException($"PoseEstimator: the pose ({p.X}, {p.Y}, {p.Heading}) must have finite coordinates and heading.", name);
        }
    }
}
