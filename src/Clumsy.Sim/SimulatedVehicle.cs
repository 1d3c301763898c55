using ClumsyCore;
using Microsoft.Extensions.Logging;

namespace Clumsy.Sim;

/// <summary>
/// A simulated steering-wheel AGV plugged in as a pilot: one steered drive wheel at
/// <see cref="SimulatedVehicleOptions.Wheelbase"/> in front of a fixed rear axle, with speed and
/// steering limits and first-order lag, steering backlash and sideslip in curves; a localisation that
/// reports late and at its own rate, with noise and jumps, fused with odometry; round obstacles and a
/// distance sensor looking along the direction of travel.
/// </summary>
/// <remarks>
/// <para><b>Model.</b> The state is the rear-axle centre (x, y), the heading θ, the actual
/// drive-wheel speed v (along the wheel) and the actual steering angle δ. Per physics step h:
/// the speed moves towards the clipped command with time constant
/// <see cref="SimulatedVehicleOptions.SpeedLag"/>, limited to
/// <see cref="SimulatedVehicleOptions.MaxAcceleration"/> while |v| grows and to the braking limit
/// <see cref="SimulatedVehicleOptions.MaxDeceleration"/> while it shrinks (a reversal brakes to zero
/// first) and, commanded to zero, brakes at the full braking limit below
/// <see cref="SimulatedVehicleOptions.StandstillSpeed"/>, so it comes to a standstill in finite time;
/// the steering angle moves towards the clipped command with time constant
/// <see cref="SimulatedVehicleOptions.SteeringLag"/>, at most
/// <see cref="SimulatedVehicleOptions.MaxSteeringRate"/>; then the rear axle moves at
/// <c>v·cos δ</c> along θ and θ turns at <c>v·sin δ / L</c> (midpoint rule). With
/// <see cref="SimulatedVehicleOptions.SteeringBacklash"/> the δ of the kinematics is the wheel's, which
/// stays within half the play of the steering motor's angle; with
/// <see cref="SimulatedVehicleOptions.LateralSlip"/> the motion slips outwards by an angle proportional
/// to the lateral acceleration <c>v·ω</c>. Beside the true state the step integrates the odometry: the
/// same kinematics on what the encoders see (the motor's steering angle, the wheel speed off by
/// <see cref="SimulatedVehicleOptions.OdometryError"/>, no slip).</para>
/// <para><b>Time.</b> Physics is integrated lazily: whenever a reader is called or a command is
/// about to change (<see cref="BeforeCommandChange"/>), the state is brought from the last
/// integrated step up to <see cref="PilotBase.Clock"/>'s time in fixed
/// <see cref="SimulatedVehicleOptions.PhysicsStep"/> steps, with the commands in force over that
/// span (read from <see cref="PilotBase.DObject"/>). Steps lie on a fixed grid from the moment the
/// vehicle was made; a reading between two grid points extrapolates the last part without committing
/// it, so who reads when does not change the trajectory. A command written inside a step takes effect
/// from that step's start (at most one step early). On a <see cref="VirtualClock"/> a run is therefore
/// deterministic for a given <see cref="SimulatedVehicleOptions.Seed"/>.</para>
/// <para><b>Localisation.</b> With <see cref="SimulatedVehicleOptions.LocalizationRate"/> 0,
/// <see cref="ReadPose"/> is the true pose now plus seeded Gaussian noise (Box–Muller), a fresh draw at
/// each reading. Otherwise the localisation takes a fix at every period (on a grid from the moment the
/// vehicle was made): the true pose then, plus noise and its current jump offset, time-stamped with
/// that instant, and reports it <see cref="SimulatedVehicleOptions.LocalizationLatency"/> later
/// (<see cref="ReadLocalization"/>). Fixes are taken and reported as the physics passes their instants,
/// so they too do not depend on who reads when. <see cref="ReadPose"/>, what the movements steer on, is
/// then the odometry pose corrected by the reported fixes (<see cref="PoseEstimator"/>, fed with the
/// odometry every 10 ms; see its remarks for how latency is undone), or with
/// <see cref="SimulatedVehicleOptions.OdometryFusionGain"/> 0 the last fix as it is.</para>
/// <para><b>Sensors.</b> <see cref="ReadObstacle"/> reports the distance from the front of the body (rear axle +
/// wheelbase + front overhang; the rear of the body when reversing) to the nearest obstacle surface
/// inside the corridor of the vehicle's width, or infinity when none is within range, and
/// <c>Valid = false</c> while <see cref="SensorFailed"/> is set. <see cref="ReadSteeringAngle"/> is the
/// steering motor's angle (the wheel's, but for the backlash).</para>
/// <para><b>Other vehicles.</b> On a <see cref="SimulatedFloor"/>, the others' bodies are obstacles too:
/// the sensor sees them, and touching one is a collision (<see cref="Collided"/>,
/// <see cref="MinObstacleClearance"/>).</para>
/// <para><b>Threads.</b> Every member is thread-safe (one private lock; the readers are called from
/// the DriveTask's loop thread, its condition thread and the watchdog).</para>
/// </remarks>
public sealed class SimulatedVehicle : PilotBase
{
    /// <summary>Below this the steering angle snaps to its command, rad.</summary>
    private const double SteerSnap = 1e-9;

    /// <summary>Standard gravity, mm/s².</summary>
    private const double G = 9806.65;

    /// <summary>How often the odometry is handed to the pose estimator, ns.</summary>
    private const long OdometryPeriodNs = 10 * DriveClock.NanosecondsPerMillisecond;

    /// <summary>Guards the state, the obstacles and the noise generators.</summary>
    private readonly Lock _lock = new();

    /// <summary>The drive the movements command.</summary>
    private readonly DObject _wheel;

    /// <summary>The physics step, ns.</summary>
    private readonly long _stepNs;

    /// <summary>The physics step, s.</summary>
    private readonly double _stepS;

    /// <summary>1 − e^(−h/SpeedLag) for a full step.</summary>
    private readonly double _speedBlend;

    /// <summary>1 − e^(−h/SteeringLag) for a full step.</summary>
    private readonly double _steerBlend;

    /// <summary>Noise of the pose reader.</summary>
    private readonly Gaussian _poseNoise;

    /// <summary>Noise of the obstacle sensor.</summary>
    private readonly Gaussian _sensorNoise;

    /// <summary>The obstacles. Under <see cref="_lock"/>.</summary>
    private readonly List<Obstacle> _obstacles = [];

    /// <summary>The state at <see cref="_time"/>. Under <see cref="_lock"/>.</summary>
    private State _state;

    /// <summary>The grid time the state is integrated to. Under <see cref="_lock"/>.</summary>
    private long _time;

    /// <summary>Whether the footprint ever overlapped an obstacle. Under <see cref="_lock"/>.</summary>
    private bool _collided;

    /// <summary>The least footprint-to-obstacle clearance seen, mm. Under <see cref="_lock"/>.</summary>
    private double _minClearance = double.PositiveInfinity;

    /// <summary>Whether the obstacle sensor is failed.</summary>
    private volatile bool _sensorFailed;

    /// <summary>What <see cref="ReadPose"/> returned last. Under <see cref="_lock"/>.</summary>
    private Pose _lastPoseReading;

    /// <summary>The localisation's fixes and jumps; null with <see cref="SimulatedVehicleOptions.LocalizationRate"/> 0.</summary>
    private readonly Localization? _localization;

    /// <summary>Guards the pose published to the floor; a leaf lock, never held while taking another.</summary>
    private readonly Lock _publishLock = new();

    /// <summary>The floor the vehicle shares with others, or null.</summary>
    private volatile SimulatedFloor? _floor;

    /// <summary>The true pose last published to the floor. Under <see cref="_publishLock"/>.</summary>
    private (double X, double Y, double Heading) _published;

    /// <summary>The least clearance another vehicle on the floor measured to this one, mm. Under <see cref="_publishLock"/>.</summary>
    private double _struckClearance = double.PositiveInfinity;

    /// <summary>Creates the vehicle at the options' start pose, standing still, and adds its drive "wheel".</summary>
    /// <param name="name">A name for logs and errors.</param>
    /// <param name="clock">The clock its DriveTasks, watchdog and physics run on.</param>
    /// <param name="options">The vehicle's parameters; null for <see cref="SimulatedVehicleOptions.Default"/>.</param>
    /// <param name="logger">Where to log; null for nowhere.</param>
    /// <exception cref="ArgumentException">An option is out of range (the message lists every one), or <paramref name="name"/> is empty.</exception>
    /// <exception cref="ArgumentNullException"><paramref name="clock"/> is null.</exception>
    public SimulatedVehicle(string name, DriveClock clock, SimulatedVehicleOptions? options = null, ILogger? logger = null)
        : base(name, CheckOptions(clock, options), logger)
    {
        SimulatedVehicleOptions o = options ?? SimulatedVehicleOptions.Default;
        Options = o;
        _stepNs = Math.Max(1, (long)Math.Round(o.PhysicsStep * DriveClock.NanosecondsPerMillisecond));
        _stepS = _stepNs / 1e9;
        _speedBlend = Blend(_stepS, o.SpeedLag);
        _steerBlend = Blend(_stepS, o.SteeringLag);
        _poseNoise = new Gaussian(o.Seed);
        _sensorNoise = new Gaussian(unchecked((o.Seed * 31) + 0x5EED));
        _state = new State(o.StartX, o.StartY, o.StartHeading, 0, 0, 0, 0, o.StartX, o.StartY, o.StartHeading);
        _time = clock.Timestamp;
        if (o.LocalizationRate > 0)
        {
            _localization = new Localization(o, _time, _poseNoise);
            _localization.Start(_state);
        }

        _wheel = AddDrive("wheel");
    }

    /// <summary>The vehicle's parameters.</summary>
    public SimulatedVehicleOptions Options { get; }

    /// <summary>The true pose (no noise) now.</summary>
    public Pose TruePose
    {
        get
        {
            SimulatedVehicleState s = Snapshot();
            return new Pose(s.X, s.Y, s.Heading, s.Timestamp);
        }
    }

    /// <summary>
    /// What <see cref="ReadPose"/> returned last (the pose a movement steered on), or the default pose
    /// before the first reading. Reading it takes no noise sample, so it does not change the run.
    /// </summary>
    public Pose LastPoseReading
    {
        get
        {
            lock (_lock)
            {
                return _lastPoseReading;
            }
        }
    }

    /// <summary>The actual drive-wheel speed now, mm/s (negative when reversing).</summary>
    public double ActualSpeed => Snapshot().Speed;

    /// <summary>The actual steering angle now, rad.</summary>
    public double ActualSteeringAngle => Snapshot().SteeringAngle;

    /// <summary>The distance the reference point (rear-axle centre) has travelled, mm, either way.</summary>
    public double Odometer => Snapshot().Odometer;

    /// <summary>Whether the footprint (a rectangle: rear overhang + wheelbase + front overhang by the width) has ever touched or overlapped an obstacle or, on a <see cref="SimulatedFloor"/>, another vehicle (whichever of the two moved into the other).</summary>
    public bool Collided
    {
        get
        {
            lock (_lock)
            {
                AdvanceTo(Clock.Timestamp);
                return _collided || StruckClearance <= 0;
            }
        }
    }

    /// <summary>
    /// The least clearance between the footprint and any obstacle surface seen so far (at physics
    /// steps), mm; zero or negative after a collision, infinity if there never was an obstacle.
    /// </summary>
    public double MinObstacleClearance
    {
        get
        {
            lock (_lock)
            {
                AdvanceTo(Clock.Timestamp);
                return Math.Min(_minClearance, StruckClearance);
            }
        }
    }

    /// <summary>The obstacles now in the world.</summary>
    public IReadOnlyList<Obstacle> Obstacles
    {
        get
        {
            lock (_lock)
            {
                return _obstacles.ToArray();
            }
        }
    }

    /// <summary>The floor this vehicle shares with other vehicles (<see cref="SimulatedFloor.Add"/>), or null.</summary>
    public SimulatedFloor? Floor => _floor;

    /// <summary>Simulates a failed obstacle sensor: while true, <see cref="ReadObstacle"/> returns <c>Valid = false</c>.</summary>
    public bool SensorFailed
    {
        get => _sensorFailed;
        set => _sensorFailed = value;
    }

    /// <summary>Puts an obstacle into the world, from now on.</summary>
    /// <param name="obstacle">The obstacle.</param>
    /// <exception cref="ArgumentNullException"><paramref name="obstacle"/> is null.</exception>
    public void AddObstacle(Obstacle obstacle)
    {
        ArgumentNullException.ThrowIfNull(obstacle);
        lock (_lock)
        {
            AdvanceTo(Clock.Timestamp);
            _obstacles.Add(obstacle);
            CheckClearance(_state);
        }
    }

    /// <summary>Takes an obstacle (the first equal one) out of the world, from now on.</summary>
    /// <param name="obstacle">The obstacle.</param>
    /// <returns>True if it was there.</returns>
    /// <exception cref="ArgumentNullException"><paramref name="obstacle"/> is null.</exception>
    public bool RemoveObstacle(Obstacle obstacle)
    {
        ArgumentNullException.ThrowIfNull(obstacle);
        lock (_lock)
        {
            AdvanceTo(Clock.Timestamp);
            return _obstacles.Remove(obstacle);
        }
    }

    /// <summary>The whole true state now, read at one instant.</summary>
    /// <returns>The state.</returns>
    public SimulatedVehicleState Snapshot()
    {
        lock (_lock)
        {
            long now = Clock.Timestamp;
            (State s, double cmdV, double cmdA) = Current(now);
            return new SimulatedVehicleState(now, s.X, s.Y, Wrap(s.Heading), s.V, s.Wheel, s.Odometer, cmdV, cmdA);
        }
    }

    /// <summary>
    /// The pose the movements steer on: with a localisation rate, the odometry pose corrected by the
    /// fixes reported so far (or the last fix itself with fusion gain 0); without one, the true pose
    /// plus Gaussian noise. See the remarks.
    /// </summary>
    /// <returns>The pose, time-stamped now (the last fix: when it was measured).</returns>
    public override Pose ReadPose()
    {
        lock (_lock)
        {
            long now = Clock.Timestamp;
            State s = Current(now).State;
            if (_localization is not null)
            {
                _lastPoseReading = _localization.Estimator is PoseEstimator estimator
                    ? estimator.Correct(new Pose(s.OX, s.OY, s.OH, now))
                    : _localization.LastFix;
                return _lastPoseReading;
            }

            _lastPoseReading = Noisy(Options, _poseNoise, s.X, s.Y, s.Heading, now);
            return _lastPoseReading;
        }
    }

    /// <summary>
    /// The last fix the localisation has reported: where the vehicle was (plus noise and jump offset)
    /// when the fix was measured, time-stamped with that instant. Without a localisation rate, the
    /// same as <see cref="ReadPose"/>.
    /// </summary>
    /// <returns>The fix.</returns>
    public Pose ReadLocalization()
    {
        if (_localization is null)
        {
            return ReadPose();
        }

        lock (_lock)
        {
            AdvanceTo(Clock.Timestamp);
            return _localization.LastFix;
        }
    }

    /// <summary>
    /// The odometry pose now: where the encoders say the vehicle is, integrated from the start pose
    /// (they see the motor's steering angle and the wheel speed off by
    /// <see cref="SimulatedVehicleOptions.OdometryError"/>, and no slip).
    /// </summary>
    /// <returns>The odometry pose, time-stamped now; the heading unwrapped.</returns>
    public Pose ReadOdometry()
    {
        lock (_lock)
        {
            long now = Clock.Timestamp;
            State s = Current(now).State;
            return new Pose(s.OX, s.OY, s.OH, now);
        }
    }

    /// <summary>The odometry pose now (<see cref="ReadOdometry"/>): the simulated vehicle always has one.</summary>
    /// <param name="odometry">The odometry pose.</param>
    /// <returns>True.</returns>
    public override bool TryReadOdometry(out Pose odometry)
    {
        odometry = ReadOdometry();
        return true;
    }

    /// <summary>The distance from the front (or, reversing, the rear) of the body to the nearest obstacle in the corridor ahead.</summary>
    /// <returns>The reading, time-stamped now; infinity when nothing is within range; not valid while <see cref="SensorFailed"/>.</returns>
    public override ObstacleReading ReadObstacle()
    {
        lock (_lock)
        {
            long now = Clock.Timestamp;
            (State s, double cmdV, _) = Current(now);
            if (_sensorFailed)
            {
                return new ObstacleReading(double.NaN, now, false);
            }

            bool backward = Math.Abs(s.V) > 1 ? s.V < 0 : cmdV < 0;
            double d = SensorDistance(s, backward);
            if (d > Options.ObstacleSensorRange)
            {
                return new ObstacleReading(double.PositiveInfinity, now, true);
            }

            if (Options.ObstacleSensorNoise > 0)
            {
                d = Math.Max(0, d + (Options.ObstacleSensorNoise * _sensorNoise.Next()));
            }

            return new ObstacleReading(d, now, true);
        }
    }

    /// <summary>The steering encoder: the angle of the steering motor (the wheel's but for the backlash).</summary>
    /// <returns>rad.</returns>
    public override double ReadSteeringAngle()
    {
        lock (_lock)
        {
            return Current(Clock.Timestamp).State.Delta;
        }
    }

    /// <summary>The simulated wheelbase, <see cref="SimulatedVehicleOptions.Wheelbase"/>.</summary>
    public override double Wheelbase => Options.Wheelbase;

    /// <summary>Brings the physics up to now with the commands still in force, before a command changes.</summary>
    protected internal override void BeforeCommandChange()
    {
        lock (_lock)
        {
            AdvanceTo(Clock.Timestamp);
        }
    }

    /// <summary>Joins a floor (called by <see cref="SimulatedFloor.Add"/> under the floor's lock).</summary>
    internal void JoinFloor(SimulatedFloor floor)
    {
        lock (_lock)
        {
            if (_floor is not null)
            {
                throw new InvalidOperationException($"Vehicle '{Name}' is already on a floor; a vehicle can be on one floor only.");
            }

            AdvanceTo(Clock.Timestamp);
            _floor = floor;
            Publish();
        }
    }

    /// <summary>The true pose this vehicle last published to its floor.</summary>
    internal (double X, double Y, double Heading) PublishedPose
    {
        get
        {
            lock (_publishLock)
            {
                return _published;
            }
        }
    }

    /// <summary>The least clearance other vehicles measured to this one (a standing vehicle that is hit does not step its own physics).</summary>
    private double StruckClearance
    {
        get
        {
            lock (_publishLock)
            {
                return _struckClearance;
            }
        }
    }

    /// <summary>Another vehicle measured this clearance to this one's body.</summary>
    private void Struck(double clearance)
    {
        lock (_publishLock)
        {
            _struckClearance = Math.Min(_struckClearance, clearance);
        }
    }

    /// <summary>Publishes the committed state's pose to the floor. Under <see cref="_lock"/>.</summary>
    private void Publish()
    {
        lock (_publishLock)
        {
            _published = (_state.X, _state.Y, _state.Heading);
        }
    }

    /// <summary>Checks the options before the base constructor starts the watchdog.</summary>
    private static DriveClock CheckOptions(DriveClock clock, SimulatedVehicleOptions? options)
    {
        (options ?? SimulatedVehicleOptions.Default).ThrowIfInvalid();
        return clock;
    }

    /// <summary>A pose plus the options' Gaussian noise on each coordinate and the heading (drawn in that order), heading wrapped.</summary>
    private static Pose Noisy(SimulatedVehicleOptions o, Gaussian noise, double x, double y, double heading, long timestamp)
    {
        if (o.PoseNoise > 0)
        {
            x += o.PoseNoise * noise.Next();
            y += o.PoseNoise * noise.Next();
        }

        if (o.HeadingNoise > 0)
        {
            heading += o.HeadingNoise * noise.Next();
        }

        return new Pose(x, y, Wrap(heading), timestamp);
    }

    private static double Blend(double h, double lag) => lag > 0 ? -double.ExpM1(-h / lag) : 1;

    private static double Wrap(double angle) => Math.IEEERemainder(angle, 2 * Math.PI);

    /// <summary>Integrates whole steps up to <paramref name="now"/>. Under the lock.</summary>
    private void AdvanceTo(long now)
    {
        if (now - _time < _stepNs)
        {
            return;
        }

        (double cmdV, double cmdA) = _wheel.Read();
        long steps = (now - _time) / _stepNs;
        SimulatedFloor? floor = _floor;
        bool watch = _obstacles.Count > 0 || floor?.Snapshot.Length > 1;
        for (long i = 0; i < steps; i++)
        {
            if (AtRest(_state, cmdV, cmdA))
            {
                long end = _time + ((steps - i) * _stepNs);
                _localization?.Rest(_state, _time, end);
                _time = end;
                break;
            }

            _state = Step(_state, cmdV, cmdA, _stepS, _speedBlend, _steerBlend);
            _time += _stepNs;
            if (watch)
            {
                CheckClearance(_state);
            }

            _localization?.Moved(_state, _time);
        }

        if (floor is not null)
        {
            Publish();
        }
    }

    /// <summary>The state at <paramref name="now"/> (committing whole steps only) and the commands in force. Under the lock.</summary>
    private (State State, double CmdV, double CmdA) Current(long now)
    {
        AdvanceTo(now);
        (double cmdV, double cmdA) = _wheel.Read();
        long rest = now - _time;
        if (rest <= 0 || AtRest(_state, cmdV, cmdA))
        {
            return (_state, cmdV, cmdA);
        }

        double h = rest / 1e9;
        return (Step(_state, cmdV, cmdA, h, Blend(h, Options.SpeedLag), Blend(h, Options.SteeringLag)), cmdV, cmdA);
    }

    private static bool AtRest(in State s, double cmdV, double cmdA) => s.V == 0 && cmdV == 0 && s.Delta == cmdA;

    /// <summary>One physics step of <paramref name="h"/> seconds.</summary>
    private State Step(in State s, double cmdV, double cmdA, double h, double speedBlend, double steerBlend)
    {
        SimulatedVehicleOptions o = Options;

        // Drive wheel speed: first-order lag, then the acceleration or braking limit.
        double target = Math.Clamp(cmdV, -o.MaxSpeed, o.MaxSpeed);
        double v = s.V;
        double dv = (target - v) * speedBlend;
        if (target == 0 && Math.Abs(v) < o.StandstillSpeed)
        {
            dv = -v; // the last mm/s: brake to a standstill at the braking limit (clamped below)
        }

        bool braking = v != 0 && Math.Sign(dv) != Math.Sign(v) && dv != 0;
        double limit = (braking ? o.MaxDeceleration : o.MaxAcceleration) * h;
        dv = Math.Clamp(dv, -limit, limit);
        double nv = v + dv;
        if (braking && Math.Sign(nv) == -Math.Sign(v))
        {
            nv = 0; // a reversal stops first
        }

        // Steering motor: first-order lag, then the rate limit and the end stops.
        double targetA = Math.Clamp(cmdA, -o.MaxSteeringAngle, o.MaxSteeringAngle);
        double d = s.Delta;
        double dd = Math.Clamp((targetA - d) * steerBlend, -o.MaxSteeringRate * h, o.MaxSteeringRate * h);
        double nd = d + dd;
        if (Math.Abs(targetA - nd) < SteerSnap)
        {
            nd = targetA;
        }

        // The wheel follows the motor only when the play is taken up.
        double play = 0.5 * o.SteeringBacklash;
        double nw = Math.Clamp(s.Wheel, nd - play, nd + play);

        // Kinematics of the rear-axle centre, midpoint rule; sideslip outwards in proportion to v·ω.
        double vm = 0.5 * (v + nv);
        double dm = 0.5 * (s.Wheel + nw);
        double vr = vm * Math.Cos(dm);
        double w = vm * Math.Sin(dm) / o.Wheelbase;
        double hm = s.Heading + (0.5 * w * h);
        double slip = -o.LateralSlip * (vr * w / G) * Math.Abs(vr);
        double cos = Math.Cos(hm);
        double sin = Math.Sin(hm);

        // Odometry: the same kinematics on what the encoders see.
        double vo = vm * (1 + o.OdometryError);
        double dmo = 0.5 * (d + nd);
        double vro = vo * Math.Cos(dmo);
        double wo = vo * Math.Sin(dmo) / o.Wheelbase;
        double hmo = s.OH + (0.5 * wo * h);
        return new State(
            s.X + (((vr * cos) - (slip * sin)) * h),
            s.Y + (((vr * sin) + (slip * cos)) * h),
            s.Heading + (w * h),
            nv,
            nd,
            nw,
            s.Odometer + (Math.Sqrt((vr * vr) + (slip * slip)) * h),
            s.OX + (vro * h * Math.Cos(hmo)),
            s.OY + (vro * h * Math.Sin(hmo)),
            s.OH + (wo * h));
    }

    /// <summary>Updates the least clearance and the collision flag for state <paramref name="s"/>. Under the lock.</summary>
    private void CheckClearance(in State s)
    {
        SimulatedVehicleOptions o = Options;
        double cos = Math.Cos(s.Heading);
        double sin = Math.Sin(s.Heading);
        double front = o.Wheelbase + o.FrontOverhang;
        double rear = -o.RearOverhang;
        double half = o.Width / 2;
        foreach (Obstacle ob in _obstacles)
        {
            double dx = ob.X - s.X;
            double dy = ob.Y - s.Y;
            double bx = (dx * cos) + (dy * sin);
            double by = (-dx * sin) + (dy * cos);
            double ex = Math.Max(Math.Max(rear - bx, bx - front), 0);
            double ey = Math.Max(Math.Abs(by) - half, 0);
            double dist = ex > 0 || ey > 0
                ? Math.Sqrt((ex * ex) + (ey * ey))
                : -Math.Min(Math.Min(bx - rear, front - bx), half - Math.Abs(by));
            double clearance = dist - ob.Radius;
            if (clearance < _minClearance)
            {
                _minClearance = clearance;
            }

            if (clearance <= 0)
            {
                _collided = true;
            }
        }

        if (_floor is not { } floor)
        {
            return;
        }

        Span<double> mx = stackalloc double[4];
        Span<double> my = stackalloc double[4];
        Span<double> ox = stackalloc double[4];
        Span<double> oy = stackalloc double[4];
        Footprint.Corners(s.X, s.Y, s.Heading, o, mx, my);
        foreach (SimulatedVehicle other in floor.Snapshot)
        {
            if (ReferenceEquals(other, this))
            {
                continue;
            }

            (double x, double y, double h) = other.PublishedPose;
            Footprint.Corners(x, y, h, other.Options, ox, oy);
            double clearance = Footprint.Clearance(mx, my, ox, oy);
            other.Struck(clearance);
            if (clearance < _minClearance)
            {
                _minClearance = clearance;
            }

            if (clearance <= 0)
            {
                _collided = true;
            }
        }
    }

    /// <summary>Distance from the body's front (or rear) to the nearest obstacle surface inside the corridor, mm; infinity if none. Under the lock.</summary>
    private double SensorDistance(in State s, bool backward)
    {
        SimulatedVehicleOptions o = Options;
        double cos = Math.Cos(s.Heading);
        double sin = Math.Sin(s.Heading);
        double origin = backward ? o.RearOverhang : o.Wheelbase + o.FrontOverhang;
        double half = o.Width / 2;
        double best = double.PositiveInfinity;
        foreach (Obstacle ob in _obstacles)
        {
            double dx = ob.X - s.X;
            double dy = ob.Y - s.Y;
            double ahead = (dx * cos) + (dy * sin);
            double side = Math.Abs((-dx * sin) + (dy * cos));
            if (backward)
            {
                ahead = -ahead;
            }

            double r = ob.Radius;
            if (side >= half + r)
            {
                continue; // outside the corridor
            }

            double outside = side - half;
            double reach = outside <= 0 ? r : Math.Sqrt((r * r) - (outside * outside));
            if (ahead + reach < origin)
            {
                continue; // wholly behind the sensor
            }

            best = Math.Min(best, Math.Max(0, ahead - reach - origin));
        }

        if (_floor is { } floor)
        {
            // The other vehicles on the floor, by their bodies.
            Span<double> ox = stackalloc double[4];
            Span<double> oy = stackalloc double[4];
            foreach (SimulatedVehicle other in floor.Snapshot)
            {
                if (ReferenceEquals(other, this))
                {
                    continue;
                }

                (double x, double y, double h) = other.PublishedPose;
                Footprint.Corners(x, y, h, other.Options, ox, oy);
                best = Math.Min(best, Footprint.AheadInCorridor(s.X, s.Y, cos, sin, origin, half, backward, ox, oy));
            }
        }

        return best;
    }

    /// <summary>
    /// The integrated state: rear-axle centre, heading (unwrapped), wheel speed, the steering motor's
    /// angle and the wheel's, odometer; and the odometry pose (what the encoders integrate).
    /// </summary>
    private readonly record struct State(
        double X, double Y, double Heading, double V, double Delta, double Wheel, double Odometer, double OX, double OY, double OH);

    /// <summary>
    /// The localisation: takes a fix at each period, reports it after the latency, jumps now and then,
    /// and feeds the pose estimator. Called under the vehicle's lock, as the physics passes each instant.
    /// </summary>
    private sealed class Localization
    {
        private readonly SimulatedVehicleOptions _o;
        private readonly long _origin;
        private readonly long _periodNs;
        private readonly long _latencyNs;
        private readonly Gaussian _noise;
#pragma warning disable CA5394 // Simulation, not security: a seeded generator is the point.
        private readonly Random _jumps;
#pragma warning restore CA5394

        /// <summary>Fixes measured and not yet reported, oldest first (a ring).</summary>
        private readonly (Pose Fix, long Report)[] _pending;
        private int _head;
        private int _pendingCount;
        private long _k;
        private long _nextOdometry;
        private double _offsetX;
        private double _offsetY;

        public Localization(SimulatedVehicleOptions o, long origin, Gaussian noise)
        {
            _o = o;
            _origin = origin;
            _periodNs = Math.Max(1, (long)Math.Round(1e9 / o.LocalizationRate));
            _latencyNs = (long)Math.Round(o.LocalizationLatency * DriveClock.NanosecondsPerMillisecond);
            _noise = noise;
#pragma warning disable CA5394
            _jumps = new Random(unchecked((o.Seed * 17) + 0x10CA1));
#pragma warning restore CA5394
            _pending = new (Pose, long)[(int)((_latencyNs / _periodNs) + 2)];

            // The first fix measured after the vehicle was made (with a latency longer than a period,
            // the fixes due before it would have been measured before it existed).
            _k = Math.Max(1, (_latencyNs + _periodNs - 1) / _periodNs);
            Estimator = o.OdometryFusionGain > 0 ? new PoseEstimator(o.OdometryFusionGain) : null;
            _nextOdometry = origin;
        }

        /// <summary>The pose estimator, null with fusion gain 0.</summary>
        public PoseEstimator? Estimator { get; }

        /// <summary>The last fix reported.</summary>
        public Pose LastFix { get; private set; }

        /// <summary>The localisation is initialised at the start pose, exactly.</summary>
        public void Start(in State s)
        {
            LastFix = new Pose(s.X, s.Y, Wrap(s.Heading), _origin);
            Estimator?.AddOdometry(new Pose(s.OX, s.OY, s.OH, _origin));
            Estimator?.AddFix(LastFix);
            _nextOdometry = _origin + OdometryPeriodNs;
            while (NextMeasure <= _origin)
            {
                Measure(s, _origin); // a fix due at the very start (latency a whole number of periods)
            }
        }

        /// <summary>The physics has stepped to state <paramref name="s"/> at <paramref name="time"/>.</summary>
        public void Moved(in State s, long time)
        {
            if (time >= _nextOdometry)
            {
                Estimator?.AddOdometry(new Pose(s.OX, s.OY, s.OH, time));
                _nextOdometry = time - ((time - _origin) % OdometryPeriodNs) + OdometryPeriodNs;
            }

            while (NextMeasure <= time)
            {
                Measure(s, time);
            }

            ReportUpTo(time);
        }

        /// <summary>The vehicle stands still in state <paramref name="s"/> from <paramref name="from"/> to <paramref name="to"/>.</summary>
        public void Rest(in State s, long from, long to)
        {
            // The pose does not change: one odometry sample at either end pins it for interpolation.
            Estimator?.AddOdometry(new Pose(s.OX, s.OY, s.OH, from));
            while (true)
            {
                long measure = NextMeasure;
                long report = _pendingCount > 0 ? _pending[_head].Report : long.MaxValue;
                if (Math.Min(measure, report) > to)
                {
                    break;
                }

                if (measure <= report)
                {
                    Measure(s, Math.Max(measure, from));
                }
                else
                {
                    ReportUpTo(report);
                }
            }

            Estimator?.AddOdometry(new Pose(s.OX, s.OY, s.OH, to));
            _nextOdometry = to - ((to - _origin) % OdometryPeriodNs) + OdometryPeriodNs;
        }

        private long NextMeasure => _origin + (_k * _periodNs) - _latencyNs;

        /// <summary>Takes fix k from state <paramref name="s"/>, which is the true state at <paramref name="at"/>.</summary>
        private void Measure(in State s, long at)
        {
#pragma warning disable CA5394
            if (_o.LocalizationJumpProbability > 0 && _jumps.NextDouble() < _o.LocalizationJumpProbability)
            {
                double a = 2 * Math.PI * _jumps.NextDouble();
                _offsetX = _o.LocalizationJump * Math.Cos(a);
                _offsetY = _o.LocalizationJump * Math.Sin(a);
            }
#pragma warning restore CA5394

            Pose fix = Noisy(_o, _noise, s.X + _offsetX, s.Y + _offsetY, s.Heading, at);
            long report = _origin + (_k * _periodNs);
            if (_pendingCount == _pending.Length)
            {
                _head = (_head + 1) % _pending.Length; // cannot happen with the ring's size; drop the oldest
                _pendingCount--;
            }

            _pending[(_head + _pendingCount) % _pending.Length] = (fix, report);
            _pendingCount++;
            _k++;
        }

        /// <summary>Reports every fix due by <paramref name="time"/>.</summary>
        private void ReportUpTo(long time)
        {
            while (_pendingCount > 0 && _pending[_head].Report <= time)
            {
                LastFix = _pending[_head].Fix;
                Estimator?.AddFix(LastFix);
                _head = (_head + 1) % _pending.Length;
                _pendingCount--;
            }
        }
    }

    /// <summary>Seeded standard normal numbers by the Box–Muller transform.</summary>
    private sealed class Gaussian(int seed)
    {
#pragma warning disable CA5394 // Simulation noise, not security: a seeded generator is the point.
        private readonly Random _random = new(seed);
#pragma warning restore CA5394

        private double _spare;
        private bool _hasSpare;

        public double Next()
        {
            if (_hasSpare)
            {
                _hasSpare = false;
                return _spare;
            }

#pragma warning disable CA5394
            double u1 = 1.0 - _random.NextDouble(); // (0, 1]
            double u2 = _random.NextDouble();
#pragma warning restore CA5394
            double r = Math.Sqrt(-2.0 * Math.Log(u1));
            double a = 2.0 * Math.PI * u2;
            _spare = r * Math.Sin(a);
            _hasSpare = true;
            return r * Math.Cos(a);
        }
    }
}
